#!/usr/bin/env bash
# How much two threads can give on this machine at all: sandbag on one thread alone, then two
# independent one-thread copies at once (pinned to cores 0 and 1: nothing shared but the
# machine), then one run on two threads. If the two copies together are no faster than the
# two-thread run, the 1 -> 2 thread speedup is bounded by the machine (shared caches, memory,
# clocks, the hypervisor), not by the engine's parallel code.
#
# Usage: bench/ceiling.sh        (env: STEPS=1500 ROUNDS=3)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${STEPS:-1500}
ROUNDS=${ROUNDS:-3}
BED=bench/liggghts/bed_H8.data.xz
[ -f "$BED" ] || { echo "no $BED" >&2; exit 2; }
[ "$(nproc)" -ge 2 ] || { echo "needs two cores, this machine has $(nproc)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
xz -dc "$BED" > "$work/bed.data"
cargo build --release -q -p sandbag-cli
bin=./target/release/sandbag

# Particle-steps per second of one thread count from a bench report.
pps() { grep -o "threads = $1: [0-9.e+]*" "$2" | awk '{print $4}'; }
run() { $bin bench --bed "$work/bed.data" --steps "$STEPS" --threads-list "$1" > "$2" 2>&1; }

for r in $(seq "$ROUNDS"); do
  run 1 "$work/alone.txt"
  taskset -c 0 $bin bench --bed "$work/bed.data" --steps "$STEPS" --threads-list 1 > "$work/c0.txt" 2>&1 &
  taskset -c 1 $bin bench --bed "$work/bed.data" --steps "$STEPS" --threads-list 1 > "$work/c1.txt" 2>&1
  wait
  run 2 "$work/two.txt"
  python3 - "$(pps 1 "$work/alone.txt")" "$(pps 1 "$work/c0.txt")" "$(pps 1 "$work/c1.txt")" \
    "$(pps 2 "$work/two.txt")" "$r" <<'PY'
import sys
alone, c0, c1, two, r = sys.argv[1:]
alone, c0, c1, two = map(float, (alone, c0, c1, two))
print(f"round {r}: 1 thread alone {alone:.3e}; two 1-thread copies at once {c0:.3e} + {c1:.3e}"
      f" = {c0 + c1:.3e} ({(c0 + c1) / alone:.2f}x); one 2-thread run {two:.3e} ({two / alone:.2f}x)")
PY
done
