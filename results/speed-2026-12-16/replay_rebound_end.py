#!/usr/bin/env python3
"""Replay the rebound end (`run.rebound_quiet_time`) on run folders that ran their whole
`run.duration`: where would each have ended, and would any result a study reads change?

    python3 replay_rebound_end.py 'STUDY/cases/*' [QUIET_S] [FRACTION]

The rule, as `crates/sandbag/src/run/drop.rs` has it: a sample is quiet when the projectile
touched nothing (projectile_force_N == 0), moves up (projectile_vz_m_s > 0) and the plate's
force is below FRACTION of its rise from the first sample to the largest so far; the run ends
at the first sample, more than 5 ms after contact, that ends QUIET_S of quiet samples, if the
projectile's free flight (2 vz / g) cannot bring it back down before contact + 50 ms.
Compared on the cut series: the largest bottom force, the impact duration (10 % level, the
studies' default) and the projectile's lowest point (the crater depth). Copied runs
(copied_from.txt) are skipped.
"""
import csv
import glob
import json
import os
import sys

pattern = sys.argv[1]
QUIET = float(sys.argv[2]) if len(sys.argv) > 2 else 2e-3
FRACTION = float(sys.argv[3]) if len(sys.argv) > 3 else 0.05
G, WINDOW = 9.81, 0.05

runs = early = 0
grain_time_old = grain_time_new = 0.0
changed = []
for d in sorted(glob.glob(pattern)):
    if not os.path.exists(f"{d}/summary.json") or os.path.exists(f"{d}/copied_from.txt"):
        continue
    s = json.load(open(f"{d}/summary.json"))
    rows = list(csv.DictReader(open(f"{d}/timeseries.csv")))
    col = lambda k: [float(r[k]) for r in rows]
    t, fb, fp, vz, z = (col(k) for k in ("time_s", "bottom_force_N", "projectile_force_N",
                                          "projectile_vz_m_s", "projectile_z_m"))
    tc, n = s["contact_time_s"], s["particles"]
    runs += 1
    f0, fmax, since, end = fb[0], fb[0], None, len(rows)
    for i in range(len(rows)):
        fmax = max(fmax, fb[i])
        quiet = fp[i] == 0 and vz[i] > 0 and fb[i] < f0 + FRACTION * (fmax - f0)
        since = (since if since is not None else t[i]) if quiet else None
        if (t[i] - tc > 5e-3 and since is not None and t[i] - since >= QUIET
                and t[i] + 2 * vz[i] / G > tc + WINDOW):
            end = i + 1
            break
    early += end < len(rows)
    grain_time_old += n * (t[-1] - t[0])
    grain_time_new += n * (t[end - 1] - t[0])

    def duration(f):
        m = max(f)
        above = [t[i] for i in range(len(f)) if f[i] > f0 + 0.1 * (m - f0)]
        return above[-1] - above[0] if above else 0.0

    if max(fb) != max(fb[:end]) or duration(fb) != duration(fb[:end]) or min(z) != min(z[:end]):
        changed.append(d)
print(f"{pattern}: {runs} runs, {early} would end early, simulated grain-time "
      f"{100 * (1 - grain_time_new / grain_time_old):.1f} % less; results changed in "
      f"{len(changed)}: {changed[:5]}")
