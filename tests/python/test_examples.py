"""The examples run as a user runs them (python3 examples/X.py) and write their figures."""

import os
import subprocess
import sys

import pytest


@pytest.mark.parametrize("name, figures", [
    ("vertical_targets", ["vertical_targets.png"]),
    ("cable_finger_ik", ["cable_finger_ik.png", "cable_finger_ik_render.png"]),
    ("gradient_check", ["gradient_check.png"]),
])
def test_example_runs_and_saves_its_figure(root, tmp_path, name, figures):
    env = dict(os.environ, SOFTMANIP_OUT=str(tmp_path), MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(root / "examples" / f"{name}.py")], capture_output=True, text=True,
                       timeout=300, env=env, cwd=root)
    assert p.returncode == 0, p.stdout + p.stderr
    for f in figures:
        data = (tmp_path / f).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
