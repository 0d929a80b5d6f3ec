#!/usr/bin/env bash
# Side-by-side speed benchmark: sandbag and LIGGGHTS 3.8.0 on the same settled H = 8 cm bed
# (26,827 grains, bench/liggghts/bed_H8.data.xz), same material, dt = 1.566e-6 s,
# skin 1 mm, one after the other on this machine:
#   1. static bed, 1 thread / 1 rank and 2 threads / 2 ranks, STEPS timed steps, ROUNDS times
#      in turn (1, 2, 1, 2, ...) for each program, the medians compared: this machine's speed
#      drifts by 10-40 % between minutes, and counts measured in turn see the same drift;
#   2. impact: projectile 1 mm above the bed at the free-fall speed, IMPACT_STEPS steps, 2 / 2.
# The last line is `speedup_vs_liggghts static_1=X static_2=Y impact_2=Z` (sandbag / LIGGGHTS).
#
# Usage: bench/run.sh    (env: STEPS=4000 ROUNDS=3 IMPACT_STEPS=20000)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${STEPS:-4000}
ROUNDS=${ROUNDS:-3}
IMPACT_STEPS=${IMPACT_STEPS:-20000}
DECK=bench/liggghts
[ -f "$DECK/bed_H8.data.xz" ] || { echo "no $DECK/bed_H8.data.xz" >&2; exit 2; }
if ! command -v liggghts >/dev/null 2>&1; then
  echo "installing LIGGGHTS (apt-get install -y liggghts)" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q liggghts >&2
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
xz -dc "$DECK/bed_H8.data.xz" > "$work/bed_H8.data"
cp "$DECK/bench.in" "$DECK/impact.in" "$DECK/materials.inc" "$work/"

cargo build --release -q -p sandbag-cli
echo "== sandbag"
./target/release/sandbag bench --bed "$work/bed_H8.data" --steps "$STEPS" --threads-list 1,2 \
  --rounds "$ROUNDS" --impact-steps "$IMPACT_STEPS" | tee "$work/sandbag.txt"

# Particle-steps per second from a LIGGGHTS log: atoms x steps / loop time.
lig_pps() {
  grep "Loop time" "$1" | tail -1 | sed 's/,.*//' | awk '{printf "%.4e", $12 * $9 / $4}'
}
echo "== LIGGGHTS $(dpkg-query -W -f='${Version}' liggghts 2>/dev/null || echo '?')"
cd "$work"
# The median of the rates on standard input; of an even count the lower one, as sandbag's
# medians (the upper cost per particle-step).
median() { sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
for r in $(seq "$ROUNDS"); do
  for np in 1 2; do
    mpirun -np $np --bind-to core liggghts -in bench.in -var infile bed_H8.data \
      -var nsteps "$STEPS" -var skin 0.001 -log none > "lig_static_$np.out" 2>&1
    p=$(lig_pps lig_static_$np.out)
    echo "$p" >> "lig_static_$np.pps"
    if [ "$ROUNDS" -gt 1 ]; then
      echo "round $r/$ROUNDS: static, $np rank(s): $p particle-steps/s"
    fi
  done
done
for np in 1 2; do
  echo "static, $np rank(s): $(median < lig_static_$np.pps) particle-steps/s (median of $ROUNDS)"
done
# nout 10: the force record every 10 steps (the deck's default of 2 makes LIGGGHTS write a
# line every other step, which sandbag does not do).
mpirun -np 2 --bind-to core liggghts -in impact.in -var bed 1 -var infile bed_H8.data \
  -var nsteps "$IMPACT_STEPS" -var nout 10 -var tag H8 -log none > lig_impact.out 2>&1
echo "impact, 2 ranks: $(lig_pps lig_impact.out) particle-steps/s"

line=$(grep '^sandbag_pps' sandbag.txt)
s1=$(echo "$line" | sed 's/.*static_1=\([^ ]*\).*/\1/')
s2=$(echo "$line" | sed 's/.*static_2=\([^ ]*\).*/\1/')
i2=$(echo "$line" | sed 's/.*impact_2=\([^ ]*\).*/\1/')
python3 - "$s1" "$s2" "$i2" "$(median < lig_static_1.pps)" "$(median < lig_static_2.pps)" "$(lig_pps lig_impact.out)" <<'PY'
import sys
s1, s2, i2, l1, l2, li = map(float, sys.argv[1:])
print(f"speedup_vs_liggghts static_1={s1/l1:.2f} static_2={s2/l2:.2f} impact_2={i2/li:.2f}")
PY
