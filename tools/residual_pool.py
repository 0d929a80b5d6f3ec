#!/usr/bin/env python3
"""A study's realisations as the coverage study's noise pool (`sandbag coverage --pool`).

    python3 tools/residual_pool.py STUDY.csv > pool.csv
    python3 tools/residual_pool.py --laws IMPACT-LAWS/study.json >> pool.csv

The first form reads a study.csv (a row per run: case, bed.thickness, max_peak_N, P_b_N,
crater_depth_m) and writes one line per run and quantity: quantity,thickness_m,case,value.
The second reads an impact-laws study's study.json (its `impact_laws.runs`) and writes the
drops' depth, stopping time, fitted d1 and k and crater width as `law_*` quantities at
each drop's bed thickness, without the header (to append to the first). `sandbag coverage`
turns each case's values into relative residuals about the case's mean.
"""
import csv
import json
import sys

QUANTITIES = ("max_peak_N", "P_b_N", "crater_depth_m")
LAWS = (
    ("law_depth_m", "depth_m"),
    ("law_stop_time_s", "stop_time_s"),
    ("law_d1_m", "d1_m"),
    ("law_k_n_m", "k_n_m"),
    ("law_crater_diameter_m", "crater_diameter_m"),
)


def study(path):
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


def laws(path):
    runs = (json.load(open(path)).get("impact_laws") or {}).get("runs") or []
    if not runs:
        sys.exit(f"{path}: no impact_laws.runs (not an impact-laws study?)")
    out = csv.writer(sys.stdout, lineterminator="\n")
    for r in runs:
        for q, key in LAWS:
            v = r.get(key)
            if v is not None and v == v:
                out.writerow([q, r["bed_thickness_m"], r["case"], f"{v:.6e}"])


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--laws":
        laws(sys.argv[2])
    elif len(sys.argv) == 2:
        study(sys.argv[1])
    else:
        sys.exit(__doc__)
