#!/bin/bash
# The five reference drops (bare plate, a 6 mm bed with the paper's law, with rolling + Tsuji, with
# Hooke, a steel projectile) with two binaries, 1 and 2 threads, both kernels: one line per run
# with its timeseries.csv's SHA-1 and whether it is the first run's. Each binary and kernel
# prepares its own beds (a cache each under OUT). About 10 s on a 2-core machine.
set -u
OLD=${1:?usage: bench/bits.sh OLD_BINARY NEW_BINARY [OUT]}; NEW=${2:?usage}; OUT=${3:-/tmp/bits}
mkdir -p "$OUT"
SMALL="--set bed.thickness=0.006 --set container.radius=0.04 --set run.duration=0.004"
declare -A CASES=(
 [bare]="--set bed.thickness=0"
 [small]="$SMALL"
 [small-rolling-tsuji]="$SMALL --set material.rolling_friction=0.05 --set material.damping_model=tsuji"
 [steel]="--set bed.thickness=0 --set projectile.young=2.0e11 --set projectile.poisson=0.3"
 [small-hooke]="$SMALL --set material.normal_model=hooke"
)
for c in "${!CASES[@]}"; do
  ref=""
  for bin in OLD NEW; do for th in 1 2; do for k in portable auto; do
    d=$OUT/$c-$bin-$th-$k; rm -rf $d
    DEM_KERNEL=$k SANDBAG_CACHE=$OUT/cache-$bin-$k ${!bin} run --quiet --threads $th ${CASES[$c]} --out $d > /dev/null 2>&1 || echo "$c $bin $th $k FAILED"
    h=$(sha1sum $d/timeseries.csv | cut -c1-12)
    [ -z "$ref" ] && ref=$h
    [ "$h" = "$ref" ] && r=same || r=DIFFERENT
    echo "$c $bin threads=$th kernel=$k $h $r"
  done; done; done
done
