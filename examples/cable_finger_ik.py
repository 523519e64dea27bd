#!/usr/bin/env python3
"""IK with bounds on the cable finger (scenes/cable-finger.json): the tension T of the cable is the
control, bounded to [0, 30]. A reachable target is met inside the bounds; a target beyond reach
ends with T on its upper bound (reported in active_bounds); tightening the bound in Python moves
the answer.

    PYTHONPATH=build/python python3 examples/cable_finger_ik.py       # writes out/cable_finger_ik.png
"""

import os
import pathlib
import sys

from _checkout import ROOT, softmanip  # noqa: E402  (python3 examples/NAME.py from a checkout)

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def describe(name, r):
    bounds = ", ".join(f"{b['name']} at its {b['bound']} bound {b['value']:g}" for b in r.active_bounds) or "none"
    print(f"{name:<22} T = {r.control[0]:8.4f}  error {r.max_feature_error:.2e}  reachable {r.reachable!s:<5}  "
          f"iterations {r.iterations:>2}  active bounds: {bounds}")


def main():
    scene = softmanip.Scene.load(str(ROOT / "scenes" / "cable-finger.json"))
    sim = softmanip.Simulator(scene)
    reachable = sim.ik()  # the scene's target
    far = sim.ik(targets=[[0.3, -0.9]])
    scene.cables[0].tension_range = (0.0, 10.0)  # edit the bound, then make a new simulator
    tight = softmanip.Simulator(scene).ik(targets=[[0.3, -0.9]])
    describe("scene's target", reachable)
    describe("beyond reach", far)
    describe("beyond reach, T <= 10", tight)

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.6))
    softmanip.plot(reachable, ax=axes[0], colorbar=False, title=f"reachable: T = {reachable.control[0]:.2f}")
    softmanip.plot(far, ax=axes[1], colorbar=False, legend=False,
                   title=f"beyond reach: T = {far.control[0]:.0f} (upper bound)")
    softmanip.plot(tight, ax=axes[2], legend=False, title=f"bound edited to [0, 10]: T = {tight.control[0]:.0f}")
    fig.tight_layout()
    out = pathlib.Path(os.environ.get("SOFTMANIP_OUT", ROOT / "out"))  # where the figure goes
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "cable_finger_ik.png", dpi=110)
    softmanip.render(reachable, out / "cable_finger_ik_render.png", title="cable finger IK (Cairo renderer)")
    print(f"wrote {out / 'cable_finger_ik.png'} and {out / 'cable_finger_ik_render.png'}")


if __name__ == "__main__":
    main()
