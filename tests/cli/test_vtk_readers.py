"""The CLI's VTK outputs read back by real VTK consumers: meshio and VTK's own
vtkXMLUnstructuredGridReader (not softmanip code). Point and cell values must equal the JSON result
of the same run, and the cell fields must follow from the points by the formulas of docs/model.md
§13 (recomputed here with numpy)."""

import json
import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
import vtk
from vtk.util.numpy_support import vtk_to_numpy

CLI = os.environ.get("SOFTMANIP_CLI", str(pathlib.Path(__file__).resolve().parents[2] / "build/apps/cli/softmanip"))


def run(tmp_path, *args):
    p = subprocess.run([CLI, *map(str, args)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return p


def read_vtk(path):
    """Points, point data and cell data through vtkXMLUnstructuredGridReader."""
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    g = r.GetOutput()
    assert g.GetNumberOfPoints() > 0
    cells = vtk_to_numpy(g.GetCells().GetConnectivityArray()).reshape(-1, 3)
    types = {g.GetCellType(i) for i in range(g.GetNumberOfCells())}
    point = {g.GetPointData().GetArrayName(i): vtk_to_numpy(g.GetPointData().GetArray(i))
             for i in range(g.GetPointData().GetNumberOfArrays())}
    cell = {g.GetCellData().GetArrayName(i): vtk_to_numpy(g.GetCellData().GetArray(i))
            for i in range(g.GetCellData().GetNumberOfArrays())}
    return vtk_to_numpy(g.GetPoints().GetData()), cells, types, point, cell


def expected_fields(x, X, tris, mu, kappa):
    """Ψ, J, σ (3×3) and von Mises of the neo-Hookean triangles, from positions alone."""
    out = {"energy_density": [], "J": [], "cauchy_stress": [], "von_mises": []}
    for a, b, c in tris:
        Dm = np.column_stack([X[b] - X[a], X[c] - X[a]])
        Ds = np.column_stack([x[b] - x[a], x[c] - x[a]])
        F = Ds @ np.linalg.inv(Dm)
        J = np.linalg.det(F)
        lnJ = np.log(J)
        psi = 0.5 * mu * (np.sum(F * F) - 2) - mu * lnJ + 0.5 * kappa * lnJ**2
        P = mu * F + (kappa * lnJ - mu) * np.linalg.inv(F).T
        s = np.zeros((3, 3))
        s[:2, :2] = P @ F.T / J
        s[2, 2] = kappa * lnJ / J
        vm = np.sqrt(0.5 * ((s[0, 0] - s[1, 1])**2 + (s[1, 1] - s[2, 2])**2 + (s[2, 2] - s[0, 0])**2)
                     + 3 * s[0, 1]**2)
        for k, v in zip(out, (psi, J, s.ravel(), vm)):
            out[k].append(v)
    return {k: np.array(v) for k, v in out.items()}


@pytest.fixture
def tip_load_scene(tmp_path):
    scene = {"mesh": {"bar": {"columns": 20, "rows": 4}}, "material": {"mu": 800, "kappa": 2500},
             "loads": [{"node": 79, "force": [0, -25]}]}
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    return scene


def test_statics_vtu_matches_the_json_result_in_meshio_and_vtk(tmp_path, tip_load_scene):
    run(tmp_path, "statics", "scene.json", "--output", "r.json", "--fields", "all")
    run(tmp_path, "statics", "scene.json", "--output", "r.vtu")
    res = json.loads((tmp_path / "r.json").read_text())
    x = np.array(res["positions"])
    m = meshio.read(tmp_path / "r.vtu")
    points, cells, types, point, cell = read_vtk(tmp_path / "r.vtu")
    X = point["rest_position"][:, :2]
    n, t = 80, 2 * 19 * 3
    assert points.shape == (n, 3) and m.points.shape == (n, 3)
    assert types == {5}  # VTK_TRIANGLE
    assert len(m.cells) == 1 and m.cells[0].type == "triangle" and m.cells[0].data.shape == (t, 3)
    np.testing.assert_array_equal(m.cells[0].data, cells)
    # Points: the deformed positions at z = 0; displacement = x − X; rest_position the bar's grid.
    for p, pd in ((points, point), (m.points, m.point_data)):
        np.testing.assert_array_equal(p[:, :2], x)
        np.testing.assert_array_equal(p[:, 2], 0.0)
        np.testing.assert_allclose(pd["displacement"][:, :2], x - pd["rest_position"][:, :2], rtol=0, atol=1e-15)
        np.testing.assert_array_equal(pd["displacement"][:, 2], 0.0)
    np.testing.assert_allclose(X[:, 0].max() - X[:, 0].min(), 1.0, rtol=1e-14)
    assert np.abs(point["displacement"]).max() > 1e-3  # the load bends the bar
    # Cells: the same numbers as the JSON's fields, in both readers.
    f = res["fields"]
    for name in ("energy_density", "J", "von_mises"):
        np.testing.assert_array_equal(cell[name], np.array(f[name]))
        np.testing.assert_array_equal(m.cell_data[name][0], np.array(f[name]))
    np.testing.assert_array_equal(cell["cauchy_stress"].reshape(t, 9), np.array(f["cauchy_stress"]))
    np.testing.assert_array_equal(m.cell_data["cauchy_stress"][0].reshape(t, 9), np.array(f["cauchy_stress"]))
    np.testing.assert_array_equal(cell["cauchy_stress"][:, 8], np.array(f["sigma_zz"]))
    # And they follow from the points by the neo-Hookean formulas.
    e = expected_fields(x, X, cells, 800.0, 2500.0)
    scale = np.abs(e["cauchy_stress"]).max()
    np.testing.assert_allclose(cell["J"], e["J"], rtol=1e-12)
    np.testing.assert_allclose(cell["energy_density"], e["energy_density"], rtol=1e-9, atol=1e-12 * scale)
    np.testing.assert_allclose(cell["cauchy_stress"], e["cauchy_stress"], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(cell["von_mises"], e["von_mises"], rtol=0, atol=1e-9 * scale)
    assert scale > 1.0


def test_simulate_pvd_frames_match_the_json_frames(tmp_path):
    run(tmp_path, "simulate", "default", "--steps", "7", "--every", "3", "--output", "frames.json", "--fields", "all")
    run(tmp_path, "simulate", "default", "--steps", "7", "--every", "3", "--output", "run.pvd")
    frames = json.loads((tmp_path / "frames.json").read_text())["frames"]
    root = ET.parse(tmp_path / "run.pvd").getroot()
    assert root.get("type") == "Collection"
    datasets = root.find("Collection").findall("DataSet")
    assert len(datasets) == len(frames) == 4  # steps 0, 3, 6 and the last, 7
    for ds, frame in zip(datasets, frames):
        assert float(ds.get("timestep")) == frame["time"]
        path = tmp_path / ds.get("file")
        m = meshio.read(path)
        points, cells, types, point, cell = read_vtk(path)
        x = np.array(frame["positions"])
        np.testing.assert_array_equal(points[:, :2], x)
        np.testing.assert_array_equal(m.points[:, :2], x)
        for name in ("energy_density", "J", "von_mises"):
            np.testing.assert_array_equal(cell[name], np.array(frame["fields"][name]))
            np.testing.assert_array_equal(m.cell_data[name][0], np.array(frame["fields"][name]))
        np.testing.assert_array_equal(cell["cauchy_stress"].reshape(-1, 9), np.array(frame["fields"]["cauchy_stress"]))
    # Frame 0 is the rest state: no displacement, J = 1, no stress.
    _, _, _, point0, cell0 = read_vtk(tmp_path / datasets[0].get("file"))
    np.testing.assert_array_equal(point0["displacement"], 0.0)
    np.testing.assert_allclose(cell0["J"], 1.0, rtol=0, atol=1e-14)
    assert np.abs(cell0["von_mises"]).max() < 1e-9


def test_ik_and_render_vtu_match_their_json(tmp_path):
    run(tmp_path, "ik", "default", "--targets", "0.5,0.75,0.5,0.25", "--regularize", "--output", "ik.json",
        "--fields", "von_mises")
    run(tmp_path, "ik", "default", "--targets", "0.5,0.75,0.5,0.25", "--regularize", "--output", "ik.vtu")
    run(tmp_path, "render", "ik.json", "--output", "render.vtu")
    res = json.loads((tmp_path / "ik.json").read_text())
    for name in ("ik.vtu", "render.vtu"):
        points, _, _, _, cell = read_vtk(tmp_path / name)
        np.testing.assert_array_equal(points[:, :2], np.array(res["positions"]))
        np.testing.assert_array_equal(cell["von_mises"], np.array(res["fields"]["von_mises"]))
        m = meshio.read(tmp_path / name)
        np.testing.assert_array_equal(m.cell_data["von_mises"][0], np.array(res["fields"]["von_mises"]))
