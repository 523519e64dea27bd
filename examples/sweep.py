#!/usr/bin/env python3
"""A workspace map of a scene (default: the cable finger, scenes/cable-finger.json) from many IK
problems on Dask.

Every target of an n x n grid for the first feature is an IK problem (the other features keep the
scene's targets; Gauss-Newton within the controls' bounds); the problems run in chunks on Dask
workers, each building its own Simulator once. A statics curve sweeps one control (--control,
default the first) over its range, the others at the scene's control. Writes one table (Parquet
if pyarrow is importable, else CSV) and a workspace plot.

    PYTHONPATH=build/python python3 examples/sweep.py                  # LocalCluster, 2 workers
    PYTHONPATH=build/python python3 examples/sweep.py --grid 20        # 400 problems
    PYTHONPATH=build/python python3 examples/sweep.py --scene scenes/three-handles.json --control 2
    PYTHONPATH=build/python python3 examples/sweep.py --scheduler tcp://host:8786   # a real cluster

With --scheduler, the workers need softmanip importable (PYTHONPATH or an installed package).
"""

import argparse
import os
import pathlib
import sys
import time

from _checkout import ROOT, softmanip  # noqa: E402  (python3 examples/NAME.py from a checkout)

import numpy as np
from softmanip import sweep


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scene", default=str(ROOT / "scenes" / "cable-finger.json"))
    p.add_argument("--grid", type=int, default=6, help="n: an n x n grid of targets (default 6)")
    p.add_argument("--box", default=None,
                   help="xmin,xmax,ymin,ymax of the target grid (default: around the finger for the cable "
                        "finger, else the rest body's bounding box grown by a fifth on every side)")
    p.add_argument("--control", type=int, default=0,
                   help="index of the control the statics curve sweeps (default 0, the first)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (default: a LocalCluster)")
    p.add_argument("--chunk", type=int, default=4, help="IK problems per task")
    p.add_argument("--method", default="gauss-newton", choices=softmanip.IK_METHODS)
    p.add_argument("--out", default=os.path.join(os.environ.get("SOFTMANIP_OUT", str(ROOT / "out")), "sweep"),
                   help="output path without extension (default: out/sweep, or $SOFTMANIP_OUT/sweep)")
    return p.parse_args(argv)


def default_box(scene, path):
    if pathlib.Path(path).name == "cable-finger.json":
        return 0.45, 1.05, -0.65, 0.15
    rest = scene.rest_positions
    lo, hi = rest.min(axis=0), rest.max(axis=0)
    pad = 0.2 * (hi - lo).max()
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad


def swept_range(sim, k):
    """[lo, hi] of control k: its bounds, or around the scene's control where a bound is infinite
    (a quarter of the body's size for a translation, half a radian for an angle, 10 otherwise)."""
    name = sim.control_names[k]
    u0 = float(sim.scene.control[k])
    rest = sim.rest_positions
    size = float(np.hypot(*(rest.max(axis=0) - rest.min(axis=0))))
    span = 0.5 if name.endswith("angle") else 0.25 * size if name.endswith((" x", " y")) else 10.0
    lo, hi = float(sim.lower_bounds[k]), float(sim.upper_bounds[k])
    lo = lo if np.isfinite(lo) else u0 - span
    hi = min(hi, 1e3) if np.isfinite(hi) else u0 + span
    return lo, hi


def main(argv=None):
    args = parse_args(argv)
    from dask.distributed import Client, LocalCluster

    scene = softmanip.Scene.load(args.scene)
    text = scene.to_json()
    sim = softmanip.Simulator(scene)
    if len(scene.features) == 0:
        sys.exit(f"sweep.py: {args.scene} has no features: there is nothing to reach")
    if sim.num_controls == 0:
        sys.exit(f"sweep.py: {args.scene} has no controls to sweep")
    if not 0 <= args.control < sim.num_controls:
        sys.exit(f"sweep.py: --control {args.control}: the scene has {sim.num_controls} controls "
                 f"({', '.join(sim.control_names)}); give an index from 0 to {sim.num_controls - 1}")
    k = args.control
    name = sim.control_names[k]
    lo, hi = swept_range(sim, k)
    print(f"sweeping control {k} ({name}) over [{lo:g}, {hi:g}] for the statics curve")
    xmin, xmax, ymin, ymax = map(float, args.box.split(",")) if args.box else default_box(scene, args.scene)
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, args.grid), np.linspace(ymin, ymax, args.grid))
    others = np.asarray(scene.targets, dtype=float)
    targets = [np.vstack([[x, y], others[1:]]) for x, y in zip(gx.ravel(), gy.ravel())]
    curve_controls = np.tile(np.asarray(scene.control, dtype=float), (31, 1))
    curve_controls[:, k] = np.linspace(lo, hi, 31)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        start = time.perf_counter()
        tasks = sweep.chunks(targets, args.chunk)
        futures = client.map(sweep.ik_rows, [text] * len(tasks), tasks, [{"method": args.method}] * len(tasks),
                             pure=False)
        curve_future = client.submit(sweep.statics_rows, text, list(enumerate(curve_controls)), pure=False)
        rows = sorted((row for chunk in client.gather(futures) for row in chunk), key=lambda r: r["index"])
        curve = curve_future.result()
        seconds = time.perf_counter() - start
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

    table = sweep.write_table(rows, out)
    ok = [r for r in rows if r.get("ok")]
    reached = sum(r["reachable"] for r in ok)
    workers = len({r["worker_pid"] for r in ok})
    print(f"{len(rows)} IK problems on {workers} worker process(es) in {seconds:.2f} s: "
          f"{reached} reachable, {sum(bool(r['active_bounds']) for r in ok)} with a control at a bound")
    print(f"wrote {table}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    rest = sim.rest_positions
    ax.triplot(rest[:, 0], rest[:, 1], sim.triangles, color="0.8", linewidth=0.3)
    tx = np.array([r["target0_x"] for r in ok])
    ty = np.array([r["target0_y"] for r in ok])
    fx = np.array([r["feature0_x"] for r in ok])
    fy = np.array([r["feature0_y"] for r in ok])
    err = np.array([max(r["max_feature_error"], 1e-12) for r in ok])
    for a, b, c, d in zip(tx, ty, fx, fy):
        ax.plot([a, c], [b, d], color="0.6", linewidth=0.5)
    sc = ax.scatter(tx, ty, c=np.log10(err), cmap="magma_r", s=30, zorder=3)
    fig.colorbar(sc, ax=ax, label="log10 feature error after IK")
    curve = [r for r in curve if r["ok"]]
    ax.plot([r["feature0_x"] for r in curve], [r["feature0_y"] for r in curve], color="tab:blue", linewidth=2,
            label=f"feature 0 for {name} {lo:g} … {hi:g} (statics)")
    ax.scatter(fx, fy, s=8, color="tab:blue", zorder=4, label="feature 0 reached")
    ax.set_aspect("equal")
    ax.set_title(f"{pathlib.Path(args.scene).stem} workspace: {len(rows)} IK problems on Dask")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(str(out) + ".png", dpi=120)
    print(f"wrote {out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
