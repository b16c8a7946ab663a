#!/usr/bin/env python3
"""The thesis chain (kb-interp steps 7, tension 0.3 -> resample 2 -> multires gains 1,1.4,1.4,1.2
-> posture tired 0.8 -> joint limits) in the NumPy reference, timed in-process (Python start-up
and CSV reading excluded). Prints the median seconds per run.

    python3 tests/reference/bench_chain.py INPUT.csv [ROUNDS]
"""

import sys
import time

import effects as ref
import make_golden as mg

m = ref.read_csv(sys.argv[1])
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 15
stages = [
    ("kb-interp", {"steps": 7, "tension": 0.3}),
    ("resample", {"rate": 2.0}),
    ("multires", {"gains": [1.0, 1.4, 1.4, 1.2]}),
    ("posture", {"posture": "tired", "weight": 0.8}),
]
times = []
for _ in range(rounds):
    t = time.perf_counter()
    mg.run_reference(m, stages, robot="khr1")
    times.append(time.perf_counter() - t)
times.sort()
print(times[len(times) // 2])
