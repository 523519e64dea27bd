"""Helpers for batch runs (examples/sweep.py): tasks that run many IK or statics problems on one
scene inside a worker, and the results table.

A task receives the scene as JSON text and builds (once per worker thread, then cached) its own
Simulator: a Scene or a Simulator would pickle too (through the scene's JSON), but the text is the
cache key, and a pickled Simulator rebuilds its model on every task. Every IK problem starts from the scene's control and the
rest positions, so a row does not depend on which worker ran it or in which order.
"""

import csv
import os
import threading
import time

import numpy as np

_local = threading.local()


def simulator_for(scene_json):
    """This thread's Simulator for a scene (built on first use, cached by the scene's JSON text)."""
    from . import Scene, Simulator

    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = {}
    sim = cache.get(scene_json)
    if sim is None:
        sim = cache[scene_json] = Simulator(Scene.from_json(scene_json))
    return sim


def ik_rows(scene_json, targets, options=None):
    """Solves one IK problem per entry of ``targets`` (each an (F, 2) array-like) on the scene;
    ``options`` are keyword arguments of Simulator.ik. Returns one dict per problem (a table row):
    targets, final controls by name, objective, errors, flags, iterations, active bounds, time."""
    from . import SolveError

    sim = simulator_for(scene_json)
    names = sim.control_names
    rows = []
    for index, t in targets:
        t = np.asarray(t, dtype=float).reshape(-1, 2)
        row = {"index": int(index)}
        for f, (tx, ty) in enumerate(t):
            row[f"target{f}_x"], row[f"target{f}_y"] = float(tx), float(ty)
        start = time.perf_counter()
        try:
            r = sim.ik(targets=t, **(options or {}))
        except SolveError as e:
            row.update({"ok": False, "message": str(e)})
            rows.append(row)
            continue
        row["ok"] = True
        for name, value in zip(names, r.control):
            row[name.replace(" ", "_")] = float(value)
        for f, (sx, sy) in enumerate(r.features):
            row[f"feature{f}_x"], row[f"feature{f}_y"] = float(sx), float(sy)
        row.update({
            "objective": float(r.objective),
            "max_feature_error": float(r.max_feature_error),
            "reachable": bool(r.reachable),
            "converged": bool(r.converged),
            "iterations": int(r.iterations),
            "active_bounds": ";".join(f"{b['name']} {b['bound']}" for b in r.active_bounds),
            "seconds": time.perf_counter() - start,
            "worker_pid": os.getpid(),
            "message": r.message,
        })
        rows.append(row)
    return rows


def statics_rows(scene_json, controls):
    """One statics solve per control (from rest each time); rows with the controls, the features'
    positions, the energy and Newton's iteration count (``ok`` False and the message for a
    control whose statics fails)."""
    from . import SolveError

    sim = simulator_for(scene_json)
    names = sim.control_names
    rows = []
    for index, u in controls:
        row = {"index": int(index)}
        for name, value in zip(names, np.atleast_1d(u)):
            row[name.replace(" ", "_")] = float(value)
        try:
            r = sim.statics(u, warm_start=False)
        except SolveError as e:
            row.update({"ok": False, "message": str(e)})
            rows.append(row)
            continue
        row["ok"] = True
        x = r.positions
        for f, feat in enumerate(sim.scene.features):
            p = sum(w * x[n] for n, w in zip(feat.nodes, feat.weights))
            row[f"feature{f}_x"], row[f"feature{f}_y"] = float(p[0]), float(p[1])
        row.update({"energy": r.energy, "iterations": r.iterations})
        rows.append(row)
    return rows


def chunks(items, size):
    """Consecutive (index, item) chunks of at most ``size`` items."""
    items = list(enumerate(items))
    return [items[k:k + size] for k in range(0, len(items), size)]


def write_table(rows, path):
    """Writes rows (dicts) to ``path`` + '.parquet' if pyarrow is importable, else ``path`` + '.csv'
    (columns: the union of the rows' keys, in first-seen order). Returns the file written."""
    columns = []
    for row in rows:
        for key in row:
            if key not in columns:
                columns.append(key)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        out = str(path) + ".csv"
        with open(out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=columns)
            w.writeheader()
            for row in rows:
                w.writerow(row)
        return out
    out = str(path) + ".parquet"
    pq.write_table(pa.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows]), out)
    return out
