"""Shared fixtures of the Python module's tests: the repository root, the CLI binary, scenes."""

import json
import os
import pathlib
import subprocess

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """The built softmanip CLI (SOFTMANIP_CLI, set by ctest; else build/apps/cli/softmanip)."""
    path = os.environ.get("SOFTMANIP_CLI", str(ROOT / "build" / "apps" / "cli" / "softmanip"))
    if not os.path.exists(path):
        pytest.fail(f"the softmanip CLI is not built at {path} (set SOFTMANIP_CLI)")
    return path


@pytest.fixture
def run_cli(cli, tmp_path):
    """Runs the CLI; returns (returncode, stdout, stderr, parsed --output JSON or None)."""

    def run(*args, output=True):
        out = tmp_path / "cli-result.json"
        cmd = [cli, *map(str, args)] + (["--output", str(out)] if output else [])
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        data = json.loads(out.read_text()) if output and p.returncode == 0 and out.exists() else None
        return p.returncode, p.stdout, p.stderr, data

    return run


def explicit_mesh_scene():
    """A small explicit mesh (a 4 x 3 node plate of 12 triangles) with one movable handle on the left
    column, one fixed on the right, a feature and a nodal load: no bar generator involved."""
    vertices, triangles = [], []
    cols, rows = 4, 3
    for c in range(cols):
        for r in range(rows):
            vertices.append([0.1 * c, 0.05 * r + 0.01 * (c % 2) * (r == 1)])
    for c in range(cols - 1):
        for r in range(rows - 1):
            a, b, d, e = c * rows + r, (c + 1) * rows + r, c * rows + r + 1, (c + 1) * rows + r + 1
            triangles += [[a, b, e], [a, e, d]]
    return {
        "mesh": {"vertices": vertices, "triangles": triangles},
        "material": {"mu": 500, "kappa": 2000},
        "gravity": [0, -9.81],
        "handles": [{"nodes": [0, 1, 2]}, {"nodes": [9, 10, 11], "fixed": True}],
        "loads": [{"node": 7, "force": [0.0, -0.05]}],
        "features": [{"node": 4}],
        "targets": [[0.1, 0.02]],
        "control": [0.01, -0.02, 0.1],
    }


@pytest.fixture
def explicit_scene_dict():
    return explicit_mesh_scene()
