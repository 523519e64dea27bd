#!/usr/bin/env python3
"""Gradient check: dO/du by the six gradient paths against central differences of O(u) taken in
Python, the finite-difference error against the step (the usual V: truncation, then round-off),
and the energy's derivative checks (softmanip.check_derivatives).

    PYTHONPATH=build/python python3 examples/gradient_check.py        # writes out/gradient_check.png
"""

import os
import pathlib
import sys

from _checkout import ROOT, softmanip  # noqa: E402  (python3 examples/NAME.py from a checkout)

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def fd(sim, u, targets, h):
    g = np.zeros_like(u)
    for k in range(len(u)):
        e = np.zeros_like(u)
        e[k] = h
        g[k] = (sim.objective(u + e, targets) - sim.objective(u - e, targets)) / (2 * h)
    return g


def main():
    sim = softmanip.Simulator(softmanip.Scene.default())
    sim.newton_tolerance = 1e-12  # equilibria to round-off, for the finite differences
    sim.newton_polish_iterations = 2
    u = np.array([0.05, 0.02, -0.03, 0.01, 0.2, -0.1])
    targets = np.array([[0.3, 0.6], [0.7, 0.4]])
    reference = fd(sim, u, targets, 1e-6)
    errors = {}
    print(f"{'path':<15}{'relative error vs Python FD':>28}")
    for path in softmanip.GRADIENT_PATHS:
        g = sim.objective_gradient(u, targets, path=path)
        errors[path] = np.linalg.norm(g - reference) / np.linalg.norm(reference)
        print(f"{path:<15}{errors[path]:>28.2e}")

    adjoint = sim.objective_gradient(u, targets, path="adjoint")
    steps = np.logspace(-9, -1, 17)
    fd_error = [np.linalg.norm(fd(sim, u, targets, h) - adjoint) / np.linalg.norm(adjoint) for h in steps]

    checks = softmanip.check_derivatives(sim.statics(u))
    print("\nenergy derivative checks at the equilibrium:")
    for c in checks:
        print(f"  {c.term:<10} gradient {c.gradient_rel_error:.1e}  Hessian {c.hessian_rel_error:.1e}  "
              f"{'pass' if c.passed else 'FAIL'}")

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    a.bar(list(errors), [max(e, 1e-17) for e in errors.values()], color="tab:blue")
    a.set_yscale("log")
    a.set_ylabel("relative error against central differences")
    a.set_title("dO/du: the six gradient paths")
    a.tick_params(axis="x", rotation=30)
    b.loglog(steps, fd_error, "o-")
    b.set_xlabel("finite-difference step h")
    b.set_ylabel("|FD(h) - adjoint| / |adjoint|")
    b.set_title("central differences against the adjoint gradient")
    fig.tight_layout()
    out = pathlib.Path(os.environ.get("SOFTMANIP_OUT", ROOT / "out"))  # where the figure goes
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "gradient_check.png", dpi=110)
    print(f"wrote {out / 'gradient_check.png'}")
    if not all(c.passed for c in checks) or max(errors.values()) > 1e-4:
        sys.exit(1)


if __name__ == "__main__":
    main()
