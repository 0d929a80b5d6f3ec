"""Bed statistics and results of two `sandbag paper` folders, side by side.

    python3 results/prep-2026-12-16/compare_paper_runs.py BEFORE_DIR AFTER_DIR

Per bed kind: C0 (core, global) and Z per realisation; for the 2 cm and 8 cm cases of the
thickness study the largest force and the crater (mean [95 % t-interval]); then, over every
case of the four studies and every metric of summary.csv, how many after-means lie inside
the before-interval and the reverse."""
import csv, sys, os

def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))

def runs(d, study, key, value):
    return [r for r in rows(os.path.join(d, study, 'study.csv')) if abs(float(r[key]) - value) < 1e-9]

def summ(d, study, key, value):
    return [r for r in rows(os.path.join(d, study, 'summary.csv')) if abs(float(r[key]) - value) < 1e-9]

def f(x, n=4):
    return f"{float(x):.{n}f}"

kinds = [
    ('8 cm, mu_dep 0.5', 'thickness', 'bed.thickness', 0.08),
    ('2 cm cut from it', 'thickness', 'bed.thickness', 0.02),
    ('8 cm, mu 0.5 -> 0', 'friction', 'material.friction', 0.0),
    ('8 cm, mu 0.5 -> 0.1', 'friction', 'material.friction', 0.1),
    ('8 cm, mu_dep 0.05', 'packing', 'bed.deposition_friction', 0.05),
    ('8 cm, mu_dep 1.0', 'packing', 'bed.deposition_friction', 1.0),
]
dirs = sys.argv[1:3]
print('| bed | run | core C0 | global C0 | Z |')
print('|---|---|---|---|---|')
for name, study, key, v in kinds:
    for tag, d in zip(('before', 'after'), dirs):
        rs = sorted(runs(d, study, key, v), key=lambda r: int(r['realisation']))
        print(f"| {name} | {tag} | {', '.join(f(r['packing_fraction']) for r in rs)} | "
              f"{', '.join(f(r['packing_fraction_global']) for r in rs)} | "
              f"{', '.join(f(r['coordination'], 3) for r in rs)} |")
print()
print('| case | run | largest force (kN) | crater (cm) | P_b (kN) |')
print('|---|---|---|---|---|')
for h in (0.02, 0.08):
    for tag, d in zip(('before', 'after'), dirs):
        s = summ(d, 'thickness', 'bed.thickness', h)[0]
        def ci(m, scale):
            return (f"{float(s[m + '_mean']) * scale:.3f} [{float(s[m + '_ci_low']) * scale:.3f}, "
                    f"{float(s[m + '_ci_high']) * scale:.3f}]")
        print(f"| H = {h * 100:g} cm | {tag} | {ci('max_peak_N', 1e-3)} | {ci('crater_depth_m', 100)} | {ci('P_b_N', 1e-3)} |")
print()
inside = [0, 0]
total = 0
for study in ('thickness', 'friction', 'packing', 'chains'):
    a = rows(os.path.join(dirs[0], study, 'summary.csv'))
    b = rows(os.path.join(dirs[1], study, 'summary.csv'))
    for ra, rb in zip(a, b):
        for k in ra:
            if not k.endswith('_mean'):
                continue
            m = k[:-5]
            try:
                vals = [float(x) for x in (ra[k], ra[m + '_ci_low'], ra[m + '_ci_high'], rb[k], rb[m + '_ci_low'], rb[m + '_ci_high'])]
            except (ValueError, KeyError):
                continue
            if any(x != x for x in vals) or vals[1] == vals[2]:
                continue
            total += 1
            inside[0] += vals[1] <= vals[3] <= vals[2]
            inside[1] += vals[4] <= vals[0] <= vals[5]
print(f"case means over every metric and case with an interval: {total}; the after-mean inside the "
      f"before-interval in {inside[0]}, the before-mean inside the after-interval in {inside[1]}")
