"""python-aiml's side of `cargo bench --bench aiml`: load an AIML set three times, then answer a
fixed list of inputs, timing each reply. Prints one JSON line: load seconds (median of three),
median and p99 reply milliseconds, and peak resident memory in MB.

    python aiml_bench.py --aiml DIR --bot-file FILE --inputs FILE --replies N
"""

import argparse
import contextlib
import glob
import io
import json
import os
import random
import resource
import statistics
import time

import aiml


def load(root, properties):
    kernel = aiml.Kernel()
    kernel.verbose(False)
    for key, value in properties:
        kernel.setBotPredicate(key, value)
    for f in sorted(glob.glob(os.path.join(root, "**", "*.aiml"), recursive=True)):
        with contextlib.redirect_stdout(io.StringIO()):
            kernel.learn(f)
    return kernel


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aiml", required=True)
    p.add_argument("--bot-file", required=True)
    p.add_argument("--inputs", required=True)
    p.add_argument("--replies", type=int, default=2000)
    a = p.parse_args()
    random.seed(1)
    properties = [
        tuple(x.strip() for x in line.split("=", 1))
        for line in open(a.bot_file, encoding="utf-8")
        if "=" in line and not line.startswith("#")
    ]
    inputs = [
        line.rstrip("\n")
        for line in open(a.inputs, encoding="utf-8")
        if line.strip() and not line.startswith("#")
    ]
    root = os.path.abspath(a.aiml)
    os.chdir(root)
    loads = []
    kernel = None
    for _ in range(3):
        kernel = None
        t = time.perf_counter()
        kernel = load(root, properties)
        loads.append(time.perf_counter() - t)
    times = []
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        for i in range(a.replies):
            t = time.perf_counter()
            kernel.respond(inputs[i % len(inputs)], "bench")
            times.append(time.perf_counter() - t)
    times.sort()
    print(json.dumps({
        "load_s": statistics.median(loads),
        "median_ms": times[len(times) // 2] * 1e3,
        "p99_ms": times[round((len(times) - 1) * 0.99)] * 1e3,
        "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }))


if __name__ == "__main__":
    main()
