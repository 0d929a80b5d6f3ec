#!/usr/bin/env bash
# The roofline's counted bytes beside the hardware's own counts, where `perf stat` has them:
# cycles, instructions and last-level-cache misses of `sandbag bench` on the paper's 8 cm bed
# (one thread), the bench run twice, STEPS and 2 x STEPS timed steps, so that the difference of
# the two counts is the timed steps' alone (the bed's reading and the probes cancel). Prints
# instructions per cycle, LLC misses x 64 B per grain-step (the bytes that came from memory)
# and the bench's own counted bytes per grain-step for comparison.
# Inside a VM that does not expose the counters, says so and exits 2.
#
# Usage: bench/counters.sh        (env: STEPS=1000)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${STEPS:-1000}
BED=bench/liggghts/bed_H8.data.xz
command -v perf >/dev/null || { echo "no perf on this machine (apt-get install linux-perf)" >&2; exit 2; }
events=cycles,instructions,LLC-load-misses,LLC-store-misses
probe=$(perf stat -x, -e "$events" true 2>&1 || true)
if [[ "$probe" == *"not supported"* || "$probe" != *instructions* ]]; then
  echo "perf has no hardware counters here (${probe%%$'\n'*}): the roofline's bytes are the counted ones" >&2
  exit 2
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
xz -dc "$BED" > "$work/bed.data"
cargo build --release -q -p sandbag-cli
count() {
  perf stat -x, -e "$events" -o "$work/perf_$1.csv" ./target/release/sandbag --threads 1 bench \
    --bed "$work/bed.data" --steps "$1" --threads-list 1 > "$work/bench_$1.txt"
}
count "$STEPS"
count $((2 * STEPS))
python3 - "$work" "$STEPS" <<'PY'
import sys
work, steps = sys.argv[1], int(sys.argv[2])
def read(n):
    c = {}
    for line in open(f"{work}/perf_{n}.csv"):
        f = line.strip().split(",")
        if len(f) > 2 and f[0].replace(".", "").isdigit():
            c[f[2]] = float(f[0])
    return c
a, b = read(steps), read(2 * steps)
d = {k: b[k] - a[k] for k in a if k in b}
text = open(f"{work}/bench_{2 * steps}.txt").read()
grains = int(text.split("static bed, ")[1].split(" grains")[0])
rows = [l.split() for l in text.splitlines() if l.startswith("step ")]
counted = float(rows[-1][1]) if rows else float("nan")
gs = grains * steps
print(f"timed steps alone ({steps} steps, {grains} grains): "
      f"{d['instructions'] / gs:.0f} instructions and {d['cycles'] / gs:.0f} cycles per grain-step, "
      f"IPC {d['instructions'] / d['cycles']:.2f}")
miss = d.get("LLC-load-misses", 0) + d.get("LLC-store-misses", 0)
print(f"LLC misses x 64 B: {miss * 64 / gs:.0f} bytes per grain-step from memory; "
      f"counted by the bench: {counted:.0f} bytes per grain-step (the step's arrays, each entry once)")
PY
