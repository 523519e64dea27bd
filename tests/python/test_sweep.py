"""examples/sweep.py on a tiny sweep: a Dask LocalCluster with 2 workers, a table and a plot."""

import csv
import os
import subprocess
import sys

import pytest


def test_sweep_example_local_cluster(root, tmp_path):
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    cmd = [sys.executable, str(root / "examples" / "sweep.py"), "--grid", "3", "--workers", "2",
           "--out", str(tmp_path / "sweep")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=240, env=env, cwd=root)
    assert p.returncode == 0, p.stdout + p.stderr
    table = tmp_path / "sweep.csv"
    parquet = tmp_path / "sweep.parquet"
    assert table.exists() or parquet.exists()
    if table.exists():
        rows = list(csv.DictReader(open(table)))
        assert len(rows) == 9
        assert all(r["ok"] == "True" for r in rows)
        assert sorted(int(r["index"]) for r in rows) == list(range(9))
        assert len({r["worker_pid"] for r in rows}) >= 1
        for r in rows:
            assert 0.0 <= float(r["cable_0_tension"]) <= 30.0
    assert (tmp_path / "sweep.png").stat().st_size > 1000


def test_sweep_helpers_in_process(root):
    import softmanip
    from softmanip import sweep

    text = softmanip.Scene.load(str(root / "scenes" / "cable-finger.json")).to_json()
    rows = sweep.ik_rows(text, sweep.chunks([[[0.9, -0.2]], [[0.6, -0.5]]], 1)[0])
    assert len(rows) == 1 and rows[0]["ok"] and rows[0]["index"] == 0
    st = sweep.statics_rows(text, [(0, [0.0]), (1, [10.0])])
    assert st[0]["feature0_y"] > st[1]["feature0_y"]
    assert sweep.simulator_for(text) is sweep.simulator_for(text)


def test_sweep_example_on_a_scene_of_several_controls(root, tmp_path):
    # The cable-cavity scene: a cable tension and a cavity pressure; the statics curve sweeps the
    # second (--control 1) and the example says so.
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    cmd = [sys.executable, str(root / "examples" / "sweep.py"), "--scene", str(root / "scenes" / "cable-cavity.json"),
           "--control", "1", "--grid", "2", "--workers", "1", "--out", str(tmp_path / "sweep")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=240, env=env, cwd=root)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "sweeping control 1 (cavity 0 pressure)" in p.stdout, p.stdout
    assert "4 IK problems" in p.stdout
    assert (tmp_path / "sweep.png").stat().st_size > 1000
    bad = subprocess.run(cmd[:4] + ["--control", "7"] + cmd[6:], capture_output=True, text=True, timeout=240,
                         env=env, cwd=root)
    assert bad.returncode != 0 and "--control 7: the scene has 2 controls" in bad.stderr
