#!/usr/bin/env bash
# Two builds of sandbag against each other on the LIGGGHTS bench bed, one thread: ROUNDS rounds,
# each running A then B, so that both see the same stretch of the machine's drift. Prints each
# round's force-pass seconds and particle-steps per second, then per build the minimum and the
# median, and the paired ratio B / A of the force pass (its median, and in how many rounds B was
# faster). With CALLGRIND=1, first the instructions of `World::run` and of the force pass
# (`Forces::block`) under callgrind for each build: exact, whatever else the machine runs.
#
# Why paired and why the minimum: on a shared VM the same binary's force pass varies by 10-30 %
# from one minute to the next. Two copies of one binary, 10 rounds (results/issue-roof-2026-12-22/):
# paired ratios 0.81-1.37, their median 1.053, the medians 13 % apart, the minima 1.6 % apart. So
# a difference under about 5 % is not decided by one such run; the minima (the least disturbed
# runs) are the steadiest figure, and callgrind's counts the only exact one.
#
# Usage: bench/ab.sh A_BINARY B_BINARY    (env: ROUNDS=10, STEPS=400, CALLGRIND=0,
#        DEM_KERNEL passes through: `portable` to time the portable kernel on an AVX-512 CPU)
# Build the two binaries first, e.g. `cargo build --release -p sandbag-cli` on each commit, and
# copy each target/release/sandbag out of the tree.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -eq 2 ] || { echo "usage: bench/ab.sh A_BINARY B_BINARY" >&2; exit 2; }
A=$1
B=$2
for b in "$A" "$B"; do
  [ -x "$b" ] || { echo "not an executable: $b" >&2; exit 2; }
done
ROUNDS=${ROUNDS:-10}
STEPS=${STEPS:-400}
CALLGRIND=${CALLGRIND:-0}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
xz -dc bench/liggghts/bed_H8.data.xz > "$work/bed.data"

if [ "$CALLGRIND" = 1 ]; then
  command -v valgrind >/dev/null || { echo "CALLGRIND=1 needs valgrind (apt-get install valgrind)" >&2; exit 2; }
  echo "instructions (callgrind, 200 timed steps, the bed's reading and the warm-up included):"
  for x in A B; do
    bin=$A
    [ $x = B ] && bin=$B
    # The portable kernel, as bench/issue.sh: valgrind runs no AVX-512.
    DEM_KERNEL=portable valgrind --tool=callgrind --callgrind-out-file="$work/cg_$x.out" "$bin" \
      --threads 1 bench --bed "$work/bed.data" --steps 200 --threads-list 1 > /dev/null 2> "$work/cg_$x.err"
    # The functions named exactly as bench/issue.sh names them, each its largest inclusive line.
    callgrind_annotate --inclusive=yes --auto=no "$work/cg_$x.out" 2>/dev/null | awk -v x=$x '
      { fn = $0; sub(/ \[.*\]$/, "", fn); sub(/^ *[0-9,]+ \([^)]*\) +[^ :]*:/, "", fn); n = $1; gsub(",", "", n) }
      fn == "dem::world::step::<impl dem::world::World>::run" && n + 0 > run + 0 { run = n; rs = $1 }
      fn == "dem::pipeline::forces::Forces::block" && n + 0 > blk + 0 { blk = n; bs = $1 }
      END {
        if (rs == "" || bs == "") { print "ab.sh: callgrind names no World::run or Forces::block (renamed?)" > "/dev/stderr"; exit 1 }
        printf "  %s  World::run %s  Forces::block %s\n", x, rs, bs
      }'
  done
fi

# The force pass's seconds and the particle-steps per second of one bench run.
one() {
  "$1" --threads 1 bench --bed "$work/bed.data" --steps "$STEPS" --threads-list 1 > "$work/run.txt" 2>&1 \
    || { cat "$work/run.txt" >&2; exit 1; }
  awk '$1=="forces" && NF==3 {f=$2} /^threads = 1:/ {p=$4} END{print f, p}' "$work/run.txt"
}

echo "round  A forces (s)  B forces (s)  B/A    A particle-steps/s  B particle-steps/s"
for r in $(seq "$ROUNDS"); do
  # Assignments, not process substitutions, so that a failed run stops the script (set -e).
  ra=$(one "$A")
  rb=$(one "$B")
  read -r fa pa <<< "$ra"
  read -r fb pb <<< "$rb"
  printf "%5d  %12s  %12s  %5.3f  %18s  %18s\n" "$r" "$fa" "$fb" "$(awk -v a="$fa" -v b="$fb" 'BEGIN{print b/a}')" "$pa" "$pb"
  echo "$fa $fb" >> "$work/pairs.txt"
done

# The median of a column of numbers on standard input (the lines sorted first).
median() { sort -g | awk '{v[NR]=$1} END{printf "%.3f", (NR%2)?v[(NR+1)/2]:(v[NR/2]+v[NR/2+1])/2}'; }
stats() { local c; c=$(cat); printf "min %.3f s, median %s s" "$(sort -g <<< "$c" | head -1)" "$(median <<< "$c")"; }
echo "A: force pass $(cut -d' ' -f1 "$work/pairs.txt" | stats)"
echo "B: force pass $(cut -d' ' -f2 "$work/pairs.txt" | stats)"
ratio=$(awk '{print $2/$1}' "$work/pairs.txt" | median)
faster=$(awk '$2<$1{n++} END{print n+0}' "$work/pairs.txt")
echo "B / A, the force pass's time: median $ratio over $ROUNDS rounds; B faster in $faster of $ROUNDS"
