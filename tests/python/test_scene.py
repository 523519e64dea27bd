"""Scenes: loading, dicts, editable fields, and errors with the CLI's JSON paths."""

import json

import numpy as np
import pytest

import softmanip


def test_default_and_load_agree(root):
    a = softmanip.Scene.default()
    b = softmanip.Scene.load("default")
    c = softmanip.Scene.load(str(root / "scenes" / "default.json"))
    assert a.to_dict() == b.to_dict()
    assert a.num_nodes == 90 and a.num_controls == 6
    assert np.array_equal(a.rest_positions, c.rest_positions)
    assert a.rest_positions.shape == (90, 2) and a.rest_positions.dtype == np.float64
    assert a.triangles.shape == (2 * 29 * 2, 3)


@pytest.mark.parametrize("name", ["cable-finger", "pneumatic-actuator", "cable-cavity", "three-handles",
                                  "tip-load", "vertical-targets", "plate-holes", "bracket-outline"])
def test_round_trip_every_scene(root, name):
    s = softmanip.Scene.load(str(root / "scenes" / f"{name}.json"))
    d = s.to_dict()
    s2 = softmanip.Scene.from_dict(d)
    assert s2.to_dict() == d
    assert s2.to_json() == s.to_json()


def test_editable_fields(explicit_scene_dict):
    s = softmanip.Scene.from_dict(explicit_scene_dict)
    s.material.mu = 800.0
    s.material.model = "stvk"
    assert s.material.mu == 800.0 and s.to_dict()["material"]["model"] == "stvk"
    s.pin_stiffness = 1e5
    s.gravity = (0.0, -1.0)
    assert np.array_equal(s.gravity, [0.0, -1.0])
    assert s.to_dict()["pin_stiffness"] == 1e5
    # Lists are edited in place.
    s.handles[1].fixed = False
    assert s.num_controls == 6
    s.control = np.zeros(6)
    s.handles[0].x_range = (-0.1, None)
    assert s.handles[0].x_range == (-0.1, None)
    s.features.append(softmanip.Feature(node=5))
    s.targets = [[0.1, 0.02], [0.1, 0.05]]
    assert s.targets.shape == (2, 2)
    s.cables.append(softmanip.Cable([softmanip.Feature(node=1), softmanip.Feature(node=10)], pull=(-0.05, 0.05),
                                    tension_range=(0, 5)))
    s.cavities.append(softmanip.Cavity([3, 4, 7, 6]))
    s.control = np.zeros(s.num_controls)
    assert s.control_names[-2:] == ["cable 0 tension", "cavity 0 pressure"]
    s.validate()
    sim = softmanip.Simulator(s)
    assert sim.num_controls == 8
    # The simulator holds a snapshot.
    s.material.mu = -1.0
    assert sim.scene.material.mu == 800.0


def test_handle_center_defaults_to_centroid():
    s = softmanip.Scene.default()
    s.handles.append(softmanip.Handle([44, 45]))
    s.control = np.zeros(9)
    sim = softmanip.Simulator(s)
    c = sim.scene.handles[2].center
    assert np.allclose(c, s.rest_positions[[44, 45]].mean(axis=0))


def test_from_dict_errors_carry_the_json_path(root, tmp_path, run_cli):
    bad = {"material": {"mu": -3}}
    with pytest.raises(ValueError) as e:
        softmanip.Scene.from_dict(bad)
    # The CLI prints the same message after "softmanip: error: ".
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(bad))
    code, _, err, _ = run_cli("statics", f, output=False)
    assert code == 2
    assert err.strip() == f"softmanip: error: {e.value}"
    assert str(e.value).startswith("/material/mu: ")


@pytest.mark.parametrize("bad, path", [
    ({"handles": [{"nodes": [0, 1000]}]}, "/handles/0/nodes/1"),
    ({"features": [{"node": 3}], "targets": []}, "/targets"),
    ({"material": {"model": "rubber"}}, "/material/model"),
    ({"control": [0, 0]}, "/control"),
])
def test_validation_paths(bad, path, tmp_path, run_cli):
    with pytest.raises(ValueError) as e:
        softmanip.Scene.from_dict(bad)
    assert str(e.value).startswith(path)
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(bad))
    code, _, err, _ = run_cli("statics", f, output=False)
    assert code == 2 and err.strip() == f"softmanip: error: {e.value}"


def test_simulator_revalidates_edits():
    s = softmanip.Scene.default()
    s.material.kappa = 0.0
    with pytest.raises(ValueError, match=r"^/material/kappa: must be a positive"):
        softmanip.Simulator(s)
    s = softmanip.Scene.default()
    s.handles[0].nodes = [0, 1, 500]
    with pytest.raises(ValueError, match=r"^/handles/0/nodes/2: node index 500 out of range"):
        softmanip.Simulator(s)


def test_load_errors(tmp_path):
    with pytest.raises(ValueError):
        softmanip.Scene.load(str(tmp_path / "missing.json"))
    f = tmp_path / "broken.json"
    f.write_text("{ not json")
    with pytest.raises(ValueError):
        softmanip.Scene.load(str(f))
    with pytest.raises(ValueError):
        softmanip.Scene.from_dict({"gravity": float("nan")})


def test_gmsh_file_relative_to_base_dir_and_warnings(root, tmp_path):
    """A mesh "file" is relative to the scene's folder (load) or to base_dir (from_json)."""
    scenes = root / "scenes"
    loaded = softmanip.Scene.load(str(scenes / "plate-holes.json"))
    assert loaded.warnings == []
    text = (scenes / "plate-holes.json").read_text()
    parsed = softmanip.Scene.from_json(text, base_dir=str(scenes))
    assert np.array_equal(parsed.rest_positions, loaded.rest_positions)
    with pytest.raises(ValueError, match=r"/mesh/file: .*plate-holes.msh: cannot read file: no such file"):
        softmanip.Scene.from_json(text, base_dir=str(tmp_path))
    # Clockwise triangles are reoriented, with a note.
    (tmp_path / "cw.msh").write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 0 1 0\n"
                                     "3 1 0 0\n$EndNodes\n$Elements\n1\n1 2 2 1 1 1 2 3\n$EndElements\n")
    s = softmanip.Scene.from_json('{"mesh": {"file": "cw.msh"}}', base_dir=str(tmp_path))
    assert len(s.warnings) == 1 and "reoriented 1 clockwise" in s.warnings[0]
    assert s.triangles.tolist() == [[0, 2, 1]]
