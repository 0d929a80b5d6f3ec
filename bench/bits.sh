#!/bin/bash
# The five reference drops (bare plate, a 6 mm bed with the paper's law, with rolling + Tsuji, with
# Hooke, a steel projectile) with two binaries, 1 and 2 threads, both kernels: one line per run
# with its timeseries.csv's SHA-1 and whether it is the first run's. Each binary and kernel
# prepares its own beds (a cache each under OUT). About 10 s on a 2-core machine; MODELS=1 adds
# five cases, one for each other model (Walton & Braun, viscous, SJKR, constant torque, Hooke+Tsuji).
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
# MODELS=1: also every other model once (each kernel form and the models that share one).
if [ "${MODELS:-0}" = 1 ]; then
  CASES+=(
   [small-walton-braun]="$SMALL --set material.normal_model=walton-braun"
   [small-viscous]="$SMALL --set material.damping_model=viscous"
   [small-sjkr]="$SMALL --set material.cohesion_energy_density=2e5"
   [small-constant-torque]="$SMALL --set material.rolling_model=constant-torque --set material.rolling_friction=0.05"
   [small-hooke-tsuji]="$SMALL --set material.normal_model=hooke --set material.damping_model=tsuji"
  )
fi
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
