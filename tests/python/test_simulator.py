"""The Simulator against the CLI (to 1e-12), shapes and dtypes, warm starts, dynamics, IK, Hessian."""

import json

import numpy as np
import pytest
import scipy.sparse as sp

import softmanip


def cli_positions(data):
    return np.array(data["positions"], dtype=float)


def test_statics_matches_cli_default(run_cli):
    code, _, err, data = run_cli("statics", "default", "--control=0.1,0.05,-0.1,0,0.3,-0.2")
    assert code == 0, err
    sim = softmanip.Simulator(softmanip.Scene.default())
    r = sim.statics([0.1, 0.05, -0.1, 0, 0.3, -0.2])
    assert r.converged and r.iterations == data["iterations"]
    assert np.max(np.abs(r.positions - cli_positions(data))) <= 1e-12
    assert abs(r.energy - data["energy"]) <= 1e-12 * max(1.0, abs(data["energy"]))
    assert r.gradient_norm == pytest.approx(data["gradient_norm"], rel=1e-6, abs=1e-12)


def test_cell_fields_match_the_cli_fields(run_cli):
    code, _, err, data = run_cli("statics", "default", "--control=0.1,0.05,-0.1,0,0.3,-0.2", "--fields", "all")
    assert code == 0, err
    sim = softmanip.Simulator(softmanip.Scene.default())
    f = sim.cell_fields(cli_positions(data))
    t = len(sim.triangles)
    assert f["cauchy_stress"].shape == (t, 3, 3) and f["J"].shape == (t,)
    for name in ("energy_density", "J", "von_mises"):
        np.testing.assert_array_equal(f[name], np.array(data["fields"][name]))
    np.testing.assert_array_equal(f["cauchy_stress"].reshape(t, 9), np.array(data["fields"]["cauchy_stress"]))
    np.testing.assert_array_equal(f["energy_density"], sim.energy_densities(cli_positions(data)))
    assert np.abs(f["von_mises"]).max() > 1.0  # the controls strain the bar
    rest = sim.cell_fields(sim.rest_positions)
    np.testing.assert_allclose(rest["J"], 1.0, rtol=0, atol=1e-14)
    assert np.abs(rest["cauchy_stress"]).max() < 1e-9


def test_statics_matches_cli_explicit_mesh(run_cli, tmp_path, explicit_scene_dict):
    f = tmp_path / "plate.json"
    f.write_text(json.dumps(explicit_scene_dict))
    code, _, err, data = run_cli("statics", f)
    assert code == 0, err
    sim = softmanip.Simulator(softmanip.Scene.load(str(f)))
    r = sim.statics()
    assert np.max(np.abs(r.positions - cli_positions(data))) <= 1e-12
    # from_dict gives the same scene, and so the same equilibrium.
    r2 = softmanip.Simulator(softmanip.Scene.from_dict(explicit_scene_dict)).statics()
    assert np.max(np.abs(r2.positions - cli_positions(data))) <= 1e-12


@pytest.mark.parametrize("scene, control", [("cable-finger", "12"), ("pneumatic-actuator", None),
                                            ("cable-cavity", None)])
def test_statics_matches_cli_actuators(run_cli, root, scene, control):
    path = root / "scenes" / f"{scene}.json"
    args = ["statics", path] + ([f"--control={control}"] if control else [])
    code, _, err, data = run_cli(*args)
    assert code == 0, err
    sim = softmanip.Simulator(softmanip.Scene.load(str(path)))
    r = sim.statics(None if control is None else [float(control)])
    assert np.max(np.abs(r.positions - cli_positions(data))) <= 1e-12


def test_result_shapes_and_dtypes():
    sim = softmanip.Simulator(softmanip.Scene.default())
    r = sim.statics(np.zeros(6))
    assert isinstance(r, softmanip.StaticsResult)
    assert r.positions.shape == (90, 2) and r.positions.dtype == np.float64
    assert r.control.shape == (6,) and r.control.dtype == np.float64
    assert isinstance(r.converged, bool) and isinstance(r.iterations, int)
    assert isinstance(r.energy, float) and isinstance(r.gradient_norm, float)
    assert r.simulator is sim
    # Positions are a view of the result's own memory, not of the simulator's state.
    assert not r.positions.flags.owndata
    before = r.positions.copy()
    sim.statics([0.05, 0, 0, 0, 0, 0])
    assert np.array_equal(r.positions, before)
    J = sim.dxdu(np.zeros(6))
    assert J.shape == (180, 6) and J.dtype == np.float64
    g = sim.gradient(r.positions, np.zeros(6))
    assert g.shape == (180,)
    assert sim.triangles.dtype.kind == "i"


def test_warm_start():
    sim = softmanip.Simulator(softmanip.Scene.default())
    u = [0.1, 0.05, -0.1, 0, 0.3, -0.2]
    cold = sim.statics(u)
    again = sim.statics(u)
    assert again.iterations == 0 and np.array_equal(again.positions, cold.positions)
    fresh = sim.statics(u, warm_start=False)
    assert fresh.iterations == cold.iterations and np.array_equal(fresh.positions, cold.positions)
    sim.reset()
    assert np.array_equal(sim.last_positions, sim.rest_positions)
    from_x0 = sim.statics(u, x0=cold.positions)
    assert from_x0.iterations == 0


def test_simulate_matches_cli(run_cli):
    code, _, err, data = run_cli("simulate", "default", "--steps", 5, "--control=0,0.02,0,0,0,0.1")
    assert code == 0, err
    sim = softmanip.Simulator(softmanip.Scene.default())
    r = sim.simulate([0, 0.02, 0, 0, 0, 0.1], steps=5)
    assert r.frames.shape == (6, 90, 2) and r.times.shape == (6,)
    cli_frames = np.array([f["positions"] for f in data["frames"]])
    assert np.max(np.abs(r.frames - cli_frames)) <= 1e-12
    assert r.iterations.shape == (5,) and r.velocities.shape == (90, 2)
    assert np.array_equal(r.positions, r.frames[-1])


def test_simulate_callable_and_keyframes():
    sim = softmanip.Simulator(softmanip.Scene.default())
    u1 = np.array([0, 0.02, 0, 0, 0, 0.1])
    const = sim.simulate(u1, steps=4, timestep=0.01)
    f = sim.simulate(lambda t: u1, steps=4, timestep=0.01)
    assert np.array_equal(const.frames, f.frames)
    ramp = sim.simulate(lambda t: u1 * t / 0.04, steps=4, timestep=0.01)
    keys = sim.simulate(np.stack([0 * u1, u1]), steps=4, timestep=0.01)
    assert np.allclose(ramp.controls, keys.controls)
    assert np.array_equal(ramp.frames, keys.frames)
    per_step = sim.simulate(ramp.controls, steps=4, timestep=0.01, times=0.01 * np.arange(1, 5))
    assert np.array_equal(per_step.frames, ramp.frames)


def test_ik_matches_cli(run_cli):
    code, _, err, data = run_cli("ik", "default", "--targets=0.2,0.55,0.8,0.5")
    assert code == 0, err
    sim = softmanip.Simulator(softmanip.Scene.default())
    r = sim.ik(targets=[[0.2, 0.55], [0.8, 0.5]])
    assert isinstance(r, softmanip.IkResult)
    assert r.converged == data["converged"] and r.reachable == data["reachable"]
    assert r.iterations == data["iterations"]
    assert np.max(np.abs(r.control - np.array(data["control"]))) <= 1e-12
    assert np.max(np.abs(r.positions - cli_positions(data))) <= 1e-12
    assert np.allclose(r.history, data["history"], rtol=1e-12, atol=1e-300)
    assert r.positions.shape == (90, 2) and r.control.shape == (6,) and r.history.dtype == np.float64


def test_ik_bounds_cable_finger(root, run_cli):
    path = root / "scenes" / "cable-finger.json"
    sim = softmanip.Simulator(softmanip.Scene.load(str(path)))
    far = [[0.3, -0.9]]  # beyond what tension 30 reaches
    r = sim.ik(targets=far)
    assert r.active_bounds and r.active_bounds[0]["bound"] == "upper"
    assert r.control[0] == pytest.approx(30.0)
    code, _, err, data = run_cli("ik", path, "--targets=0.3,-0.9")
    assert code == 0, err
    assert np.max(np.abs(r.control - np.array(data["control"]))) <= 1e-12
    assert [b["name"] for b in r.active_bounds] == [b["name"] for b in data["active_bounds"]]
    assert not r.reachable
    reach = sim.ik()  # the scene's own target is reachable
    assert reach.reachable and 0.0 < reach.control[0] < 30.0


def test_energy_gradient_hessian_consistent():
    sim = softmanip.Simulator(softmanip.Scene.load("default"))
    u = np.array([0.05, 0.02, -0.03, 0.01, 0.2, -0.1])
    x = sim.statics(u).positions + 1e-3 * np.sin(np.arange(180)).reshape(90, 2)
    e = sim.energy(x, u)
    g = sim.gradient(x, u)
    H = sim.hessian(x, u)
    assert isinstance(H, sp.csc_matrix) and H.shape == (180, 180)
    assert abs(H - H.T).max() == 0.0
    rng = np.random.default_rng(1)
    d = rng.standard_normal(180)
    eps = 1e-6
    xf = x.reshape(-1)
    fd = (sim.energy(xf + eps * d, u) - sim.energy(xf - eps * d, u)) / (2 * eps)
    assert fd == pytest.approx(g @ d, rel=1e-6)
    fdg = (sim.gradient(xf + eps * d, u) - sim.gradient(xf - eps * d, u)) / (2 * eps)
    assert np.max(np.abs(fdg - H @ d)) <= 1e-5 * np.max(np.abs(H @ d))
    assert np.isfinite(e)
    parts = sum(sim.energy(x, u, terms=[t]) for t in ["elastic", "pins", "external", "actuators"])
    assert parts == pytest.approx(e, rel=1e-12)


def test_dxdu_against_finite_differences():
    sim = softmanip.Simulator(softmanip.Scene.default())
    u = np.array([0.05, 0.02, -0.03, 0.01, 0.2, -0.1])
    J = sim.dxdu(u)
    sim.newton_tolerance = 1e-12
    sim.newton_polish_iterations = 2
    for k in range(6):
        du = np.zeros(6)
        du[k] = 1e-6
        fd = (sim.statics(u + du).positions - sim.statics(u - du).positions).reshape(-1) / 2e-6
        assert np.max(np.abs(fd - J[:, k])) <= 1e-5 * max(1.0, np.max(np.abs(J[:, k])))


def test_check_derivatives_passes():
    rows = softmanip.check_derivatives(softmanip.Scene.load("default"))
    assert [r.term for r in rows][-1] == "total"
    assert all(r.passed for r in rows)
    sim = softmanip.Simulator(softmanip.Scene.default())
    res = sim.statics([0.05, 0, 0, 0, 0.1, 0])
    assert all(r.passed for r in softmanip.check_derivatives(res))


def test_blas_threads_is_opt_in():
    import subprocess
    import sys

    code = "import softmanip; s = softmanip.Simulator(softmanip.Scene.default()); s.statics(); print(softmanip.blas_threads())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "0"  # the module never sets the BLAS's threads by itself
