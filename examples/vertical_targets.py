#!/usr/bin/env python3
"""The vertical-targets case (docs/manipulation.md): asked to stand the default bar up, plain
Gauss-Newton crumples it; the rigidity regularizer (with continuation) finds the quarter turn.

    PYTHONPATH=build/python python3 examples/vertical_targets.py      # writes out/vertical_targets.png
"""

import os
import pathlib
import sys

from _checkout import ROOT, softmanip  # noqa: E402  (python3 examples/NAME.py from a checkout)

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    scene = softmanip.Scene.load(str(ROOT / "scenes" / "vertical-targets.json"))
    sim = softmanip.Simulator(scene)
    plain = sim.ik(method="gauss-newton")
    regularized = sim.ik(method="gauss-newton", regularize=True)  # weight 1, continuation 1 -> 0.1 -> 0

    print(f"{'run':<14}{'iterations':>11}{'reached':>9}{'theta_L, theta_R [deg]':>26}{'rigid-fit rms':>15}")
    for name, r in [("plain", plain), ("regularized", regularized)]:
        angles = np.degrees(r.control[4:6])
        print(f"{name:<14}{r.iterations:>11}{str(r.reachable):>9}{angles[0]:>13.2f},{angles[1]:>11.2f}"
              f"{r.rigid_fit['rms']:>15.4f}")

    fig = plt.figure(figsize=(13, 4.2))
    a = fig.add_subplot(1, 3, 1)
    b = fig.add_subplot(1, 3, 2)
    c = fig.add_subplot(1, 3, 3)
    softmanip.plot(plain, ax=a, colorbar=False, legend=False, title="Gauss-Newton: crumpled")
    softmanip.plot(regularized, ax=b, colorbar=False, title="with the regularizer: a quarter turn")
    c.semilogy(plain.history, label="plain O")
    c.semilogy(regularized.history, label="regularized O")
    c.semilogy([d["target_objective"] for d in regularized.history_detail], "--", label="regularized O_targets")
    c.set_xlabel("iteration")
    c.set_ylabel("objective")
    c.legend()
    c.set_title("convergence")
    fig.tight_layout()
    out = pathlib.Path(os.environ.get("SOFTMANIP_OUT", ROOT / "out"))  # where the figure goes
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "vertical_targets.png", dpi=110)
    print(f"wrote {out / 'vertical_targets.png'}")


if __name__ == "__main__":
    main()
