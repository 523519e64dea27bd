"""result.write(path): the library's output table from Python. The files parse (VTU and PVD
through meshio and VTK's own reader, as tests/cli/test_vtk_readers.py reads the CLI's), the IK
result record equals the CLI's for the same scene, and a failed write leaves nothing and names the
path."""

import json
import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import softmanip

meshio = pytest.importorskip("meshio")
vtk = pytest.importorskip("vtk")
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402


def read_vtk(path):
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    g = r.GetOutput()
    assert g.GetNumberOfPoints() > 0
    cell = {g.GetCellData().GetArrayName(i): vtk_to_numpy(g.GetCellData().GetArray(i))
            for i in range(g.GetCellData().GetNumberOfArrays())}
    return vtk_to_numpy(g.GetPoints().GetData()), cell


def default_sim():
    return softmanip.Simulator(softmanip.Scene.default())


def test_the_table_lists_every_format_and_what_it_writes():
    formats = {f["extension"]: f["writes"] for f in softmanip.output_formats()}
    assert set(formats) >= {".json", ".vtu", ".pvd", ".png", ".svg", ".pdf"}
    assert "simulation" in formats[".pvd"] and "statics" not in formats[".pvd"]
    assert "ik" in formats[".json"] and "ik" in formats[".vtu"]


def test_statics_vtu_and_json_hold_the_equilibrium(tmp_path):
    sim = default_sim()
    r = sim.statics()
    assert r.write(tmp_path / "s.vtu") == str(tmp_path / "s.vtu")
    points, cell = read_vtk(tmp_path / "s.vtu")
    np.testing.assert_array_equal(points[:, :2], r.positions)
    assert np.all(points[:, 2] == 0)
    assert cell["J"].shape == (len(sim.triangles),)
    m = meshio.read(tmp_path / "s.vtu")
    np.testing.assert_array_equal(m.points[:, :2], r.positions)
    r.write(tmp_path / "s.json")
    j = json.loads((tmp_path / "s.json").read_text())
    np.testing.assert_array_equal(np.array(j["positions"]), r.positions)
    assert j["energy"] == r.energy and j["converged"] is True
    # The scene is embedded and reads back.
    assert softmanip.Scene.from_json(json.dumps(j["scene"])).to_json() == sim.scene.to_json()


def test_statics_json_equals_the_cli_result_for_the_same_scene(tmp_path, run_cli):
    code, _, err, cli = run_cli("statics", "default", "--embed-scene")
    assert code == 0, err
    r = default_sim().statics()
    r.write(tmp_path / "py.json")
    py = json.loads((tmp_path / "py.json").read_text())
    assert py["positions"] == cli["positions"] and py["control"] == cli["control"]
    for key in ("energy", "converged", "iterations", "gradient_norm", "force_scale", "message", "scene"):
        assert py[key] == cli[key], key


def test_ik_json_is_the_cli_record_for_the_same_scene(tmp_path, run_cli):
    code, _, err, cli = run_cli("ik", "default")
    assert code == 0, err
    ik = default_sim().ik()
    ik.write(tmp_path / "ik.json")
    py = json.loads((tmp_path / "ik.json").read_text())
    assert list(py) == list(cli)  # the same members in the same order
    del py["time_ms"], cli["time_ms"]  # wall time
    for key in cli:
        if key in ("history_detail", "positions", "control", "scene"):
            continue
        assert py[key] == cli[key], key
    np.testing.assert_allclose(np.array(py["positions"]), np.array(cli["positions"]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(py["control"], cli["control"], rtol=0, atol=1e-12)
    assert py["scene"] == cli["scene"]
    # The solution's equilibrium as VTK, and a picture.
    ik.write(tmp_path / "ik.vtu")
    points, _ = read_vtk(tmp_path / "ik.vtu")
    np.testing.assert_array_equal(points[:, :2], ik.positions)
    ik.write(tmp_path / "ik.png")
    assert (tmp_path / "ik.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_simulation_writes_a_pvd_series_and_its_json(tmp_path):
    sim = default_sim()
    run = sim.simulate(steps=3)
    run.write(tmp_path / "run.pvd")
    tree = ET.parse(tmp_path / "run.pvd")
    sets = tree.getroot().findall("./Collection/DataSet")
    assert [d.get("file") for d in sets] == [f"run_{k:04d}.vtu" for k in range(4)]
    np.testing.assert_allclose([float(d.get("timestep")) for d in sets], run.times)
    for k, d in enumerate(sets):
        points, _ = read_vtk(tmp_path / d.get("file"))
        np.testing.assert_array_equal(points[:, :2], run.frames[k])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.pvd"] + [f"run_{k:04d}.vtu" for k in range(4)]
    run.write(tmp_path / "run.json")
    j = json.loads((tmp_path / "run.json").read_text())
    assert j["timestep"] == run.timestep and len(j["frames"]) == 4
    np.testing.assert_array_equal(np.array(j["frames"][-1]["positions"]), run.positions)
    run.write(tmp_path / "last.vtu")
    points, _ = read_vtk(tmp_path / "last.vtu")
    np.testing.assert_array_equal(points[:, :2], run.positions)


@pytest.mark.parametrize("ext,magic", [(".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_pictures(tmp_path, ext, magic):
    default_sim().statics().write(tmp_path / ("p" + ext))
    assert (tmp_path / ("p" + ext)).read_bytes()[:len(magic)] == magic


def test_errors_name_the_path_and_leave_nothing(tmp_path):
    r = default_sim().statics()
    with pytest.raises(ValueError, match=r"x\.txt.*unsupported extension \"\.txt\" \(expected .*\.json.*\.vtu"):
        r.write(tmp_path / "x.txt")
    with pytest.raises(ValueError, match=r"\.pvd"):
        r.write(tmp_path / "x.pvd")  # a statics result is no time series
    missing = tmp_path / "no-such-folder" / "s.vtu"
    with pytest.raises(OSError, match=str(missing)):
        r.write(missing)
    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        try:
            with pytest.raises(OSError, match="locked/s.json"):
                r.write(locked / "s.json")
            assert list(locked.iterdir()) == []
        finally:
            locked.chmod(0o700)
    assert sorted(p.name for p in tmp_path.iterdir()) == (["locked"] if os.geteuid() != 0 else [])


def test_a_fifo_or_a_folder_is_never_replaced(tmp_path):
    r = default_sim().statics()
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="pipe.json.*not a regular file"):
        r.write(fifo)
    folder = tmp_path / "dir.vtu"
    folder.mkdir()
    with pytest.raises(OSError, match="dir.vtu.*is a directory"):
        r.write(folder)
    run = default_sim().simulate(steps=1)
    os.mkfifo(tmp_path / "run_0001.vtu")
    with pytest.raises(OSError, match="run_0001.vtu.*not a regular file"):
        run.write(tmp_path / "run.pvd")
    import stat
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and folder.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.vtu", "pipe.json", "run_0001.vtu"]


def test_an_existing_file_is_replaced_whole(tmp_path):
    target = tmp_path / "s.json"
    target.write_text("old")
    default_sim().statics().write(target)
    assert json.loads(target.read_text())["converged"] is True
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]  # no temporary left behind


def test_an_ik_result_still_writes_after_a_pickle_round_trip(tmp_path):
    import pickle

    ik = default_sim().ik()
    back = pickle.loads(pickle.dumps(ik))
    ik.write(tmp_path / "a.json")
    back.write(tmp_path / "b.json")
    a, b = (json.loads((tmp_path / n).read_text()) for n in ("a.json", "b.json"))
    assert a == b
