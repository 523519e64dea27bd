#!/usr/bin/env python3
"""The Python overhead of Simulator.statics on the default scene, against the same C++ call.

Protocol: one Simulator on the default scene; a first solve at u puts the warm start on the
equilibrium, so every timed call at the same u is the same work: solve_statics warm-started on a
converged x (one gradient assembly and the convergence test, no Newton iteration). The C++ figure
times that call in a C++ loop inside the extension (Simulator._time_statics: copy the warm start,
solve_statics), the Python figure times sim.statics(u) in a Python loop (argument conversion, GIL
release and re-acquire, the lock, the result object with its numpy arrays). Each figure is the
median of `--rounds` rounds of `--calls` calls, C++ and Python rounds interleaved. The overhead is
the difference. A second pair does the same at two alternating controls, so that every call runs
Newton iterations (the overhead is then the same few microseconds on a larger total).

    PYTHONPATH=build/python python3 bench/python_overhead.py [--calls 20000] [--rounds 7] [--json out.json]
"""

import argparse
import json
import os
import pathlib
import platform
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
try:
    import softmanip
except ImportError:
    sys.path.insert(0, str(ROOT / "build" / "python"))
    import softmanip

import numpy as np


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--calls", type=int, default=20000)
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--json", default=None)
    a = p.parse_args()

    sim = softmanip.Simulator(softmanip.Scene.default())
    u = np.array([0.1, 0.05, -0.1, 0.0, 0.3, -0.2])
    sim.statics(u)
    statics = sim.statics
    cpp, py = [], []
    for _ in range(a.rounds):
        cpp.append(sim._time_statics(u, a.calls))
        start = time.perf_counter()
        for _ in range(a.calls):
            statics(u)
        py.append((time.perf_counter() - start) / a.calls)
    c, q = statistics.median(cpp), statistics.median(py)

    # Alternating controls: every call runs Newton from the other control's equilibrium.
    u2 = u + np.array([0.01, 0.0, 0.0, 0.01, 0.02, 0.0])
    calls2 = max(a.calls // 50, 20)
    py2 = []
    for _ in range(a.rounds):
        start = time.perf_counter()
        for k in range(calls2):
            statics(u if k % 2 else u2)
        py2.append((time.perf_counter() - start) / calls2)
    q2 = statistics.median(py2)
    # The same alternation from C++: time each control's call from the other's equilibrium.
    cpp2 = []
    for _ in range(a.rounds):
        total = 0.0
        for k in range(calls2):
            sim.statics(u2 if k % 2 else u)  # set the warm start to the other equilibrium
            total += sim._time_statics(u if k % 2 else u2, 1)
        cpp2.append(total / calls2)
    c2 = statistics.median(cpp2)

    result = {
        "scene": "default (90 nodes, 6 controls)",
        "calls_per_round": a.calls,
        "rounds": a.rounds,
        "converged_warm_start": {"cpp_us": c * 1e6, "python_us": q * 1e6, "overhead_us": (q - c) * 1e6},
        "alternating_controls": {"cpp_us": c2 * 1e6, "python_us": q2 * 1e6, "overhead_us": (q2 - c2) * 1e6,
                                 "calls_per_round": calls2},
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "load_average": os.getloadavg()[0],
    }
    print(f"statics on the default scene, warm start converged ({a.rounds} rounds x {a.calls} calls, medians):")
    print(f"  C++ call:        {c * 1e6:8.2f} us")
    print(f"  sim.statics(u):  {q * 1e6:8.2f} us")
    print(f"  overhead:        {(q - c) * 1e6:8.2f} us per call (target <= 20 us)")
    print(f"alternating between two controls ({calls2} calls per round):")
    print(f"  C++ call:        {c2 * 1e6:8.2f} us")
    print(f"  sim.statics(u):  {q2 * 1e6:8.2f} us")
    print(f"  overhead:        {(q2 - c2) * 1e6:8.2f} us per call")
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0 if q - c <= 20e-6 else 1


if __name__ == "__main__":
    sys.exit(main())
