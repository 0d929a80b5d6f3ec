#!/usr/bin/env python3
"""The drops' work in a `sandbag paper` folder: particle-steps (steps x grains, summed from
each run's summary.json, runs copied from another study skipped) and thread-seconds. The
particle-steps do not drift with the machine's speed; the seconds do.

    python3 drop_work.py PAPER_DIR
"""
import glob
import json
import os
import sys

steps = wall = runs = 0
for d in glob.glob(os.path.join(sys.argv[1], "*", "cases", "*")):
    if os.path.exists(f"{d}/copied_from.txt") or not os.path.exists(f"{d}/summary.json"):
        continue
    s = json.load(open(f"{d}/summary.json"))
    steps += s["steps"] * s["particles"]
    wall += s["wall_time_s"]
    runs += 1
print(f"{sys.argv[1]}: {runs} runs, drop particle-steps {steps:.4e}, drop thread-s {wall:.0f}, "
      f"{steps / wall:.3e} particle-steps/s")
