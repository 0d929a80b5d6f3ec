#!/usr/bin/env python3
"""A study's realisations as the coverage study's noise pool (`sandbag coverage --pool`).

    python3 tools/residual_pool.py STUDY.csv > pool.csv

Reads a study.csv (a row per run: case, bed.thickness, max_peak_N, P_b_N, crater_depth_m)
and writes one line per run and quantity: quantity,thickness_m,case,value. `sandbag
coverage` turns each case's values into relative residuals about the case's mean.
"""
import csv
import sys

QUANTITIES = ("max_peak_N", "P_b_N", "crater_depth_m")


def main(path):
    rows = list(csv.DictReader(open(path, newline="")))
    if not rows:
        sys.exit(f"{path}: no runs")
    for col in ("case", "bed.thickness") + QUANTITIES:
        if col not in rows[0]:
            sys.exit(f"{path}: no column {col}")
    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(["quantity", "thickness_m", "case", "value"])
    for r in rows:
        for q in QUANTITIES:
            if r[q]:
                out.writerow([q, r["bed.thickness"], r["case"], r[q]])


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
