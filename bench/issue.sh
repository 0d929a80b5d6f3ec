#!/usr/bin/env bash
# The roofline's fourth roof: each stage's instructions per grain-step beside the rate this
# core retires instructions (`sandbag bench`'s "issue" figures: independent integer adds, and
# the portable force pass's own mix with nothing waiting). Where no hardware counter counts
# instructions (this project's VM), callgrind counts them: `sandbag bench` run twice under it,
# with STEPS and 2 x STEPS timed steps, so that the difference is the timed steps' alone (the
# bed's reading, the warm-up and the probes cancel). Then ROUNDS runs of the bench natively,
# each timing the stages and measuring its issue probes in the same process. The portable kernel throughout
# (valgrind runs no AVX-512).
#
# The mix is the force pass's, so only the force pass is set against it; the gather and the whole
# step against the adds' rate.
#
# Usage: bench/issue.sh        (env: STEPS=100 for callgrind, BENCH_STEPS=1000, ROUNDS=5)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${STEPS:-100}
BENCH_STEPS=${BENCH_STEPS:-1000}
ROUNDS=${ROUNDS:-5}
command -v valgrind >/dev/null || { echo "no valgrind on this machine (apt-get install valgrind)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
xz -dc bench/liggghts/bed_H8.data.xz > "$work/bed.data"
cargo build --release -q -p sandbag-cli
bin=./target/release/sandbag
export DEM_KERNEL=portable
for n in "$STEPS" $((2 * STEPS)); do
  valgrind --tool=callgrind --callgrind-out-file="$work/cg_$n.out" "$bin" --threads 1 bench \
    --bed "$work/bed.data" --steps "$n" --threads-list 1 > "$work/cg_$n.txt" 2> "$work/cg_$n.err"
  callgrind_annotate --inclusive=yes --auto=no "$work/cg_$n.out" > "$work/ann_$n.txt" 2>/dev/null
done
for r in $(seq "$ROUNDS"); do
  "$bin" --threads 1 bench --bed "$work/bed.data" --steps "$BENCH_STEPS" --threads-list 1 > "$work/bench_$r.txt"
done
python3 - "$work" "$STEPS" "$BENCH_STEPS" "$ROUNDS" <<'PY'
import re, sys
work, steps, bench_steps, rounds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
# The functions each stage's instructions are counted in (inclusive: what they inline and call).
stages = {
    "forces": "dem::pipeline::forces::Forces::block",
    "gather+kick": "dem::world::step::<impl dem::world::World>::gather_and_kick::{{closure}}",
    "step": "dem::world::step::<impl dem::world::World>::run",
}
def counts(n):
    best = {}
    for line in open(f"{work}/ann_{n}.txt"):
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+\S*?:(.*?)(?: \[.*\])?$", line)
        if not m:
            continue
        for stage, fn in stages.items():
            if m.group(2) == fn:
                best[stage] = max(best.get(stage, 0), int(m.group(1).replace(",", "")))
    missing = [s for s in stages if s not in best]
    if missing:
        sys.exit(f"issue.sh: callgrind's profile names no {stages[missing[0]]!r} (renamed?)")
    return best
a, b = counts(steps), counts(2 * steps)
grains = None
rows = []
for r in range(1, rounds + 1):
    text = open(f"{work}/bench_{r}.txt").read()
    grains = int(text.split("static bed, ")[1].split(" grains")[0])
    m = re.search(r"issue ([\d.]+) G instructions/s \(independent adds\), ([\d.]+) G", text)
    if not m:
        sys.exit("issue.sh: the bench printed no issue roofs (not x86-64 with AVX2?)")
    # The stage table's rows: name, seconds, share; the step is all of them.
    raw = {}
    for line in text.splitlines():
        f = line.split()
        if len(f) == 3 and f[0] in ("neighbour", "forces", "body+walls", "gather+kick", "integrate"):
            raw[f[0]] = float(f[1])
    pps = float(re.search(r"threads = 1: ([\d.e+]+) particle-steps/s", text).group(1))
    rows.append((pps, float(m.group(1)) * 1e9, float(m.group(2)) * 1e9, raw["forces"], sum(raw.values())))
per = {s: (b[s] - a[s]) / (steps * grains) for s in stages}
print(f"the portable kernel, {grains} grains, one thread. Instructions per grain-step (callgrind, "
      f"the difference of {steps} and {2 * steps} timed steps): force pass {per['forces']:.0f}, "
      f"gather and kick {per['gather+kick']:.0f}, whole step {per['step']:.0f}")
print(f"each round: the bench's {bench_steps} steps and its issue probes, in the same process")
print("round  particle-steps/s  adds (G/s)  mix (G/s)  force pass (G/s)  of the mix  of the adds  step (G/s)  of the adds")
for r, (pps, peak, mix, fsec, ssec) in enumerate(rows, 1):
    work_ = grains * bench_steps
    f = per["forces"] * work_ / fsec
    st = per["step"] * work_ / ssec
    print(f"{r:>5} {pps:>17.3e} {peak / 1e9:>11.2f} {mix / 1e9:>10.2f} {f / 1e9:>17.2f} {100 * f / mix:>10.1f}% "
          f"{100 * f / peak:>11.1f}% {st / 1e9:>11.2f} {100 * st / peak:>11.1f}%")
share = sorted(per["forces"] * grains * bench_steps / r[3] / r[2] for r in rows)
print(f"the force pass against its mix's rate: median {100 * share[len(share) // 2]:.0f} %, "
      f"range {100 * share[0]:.0f}-{100 * share[-1]:.0f} % over {rounds} rounds")
PY
