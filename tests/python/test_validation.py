"""Arguments are checked by the library's validate.hpp, the same functions as the CLI's options:
the same words, the argument named by its keyword, before anything is solved."""

import json

import numpy as np
import pytest

import softmanip


@pytest.fixture
def sim():
    return softmanip.Simulator(softmanip.Scene.default())


@pytest.fixture
def finger(root):
    return softmanip.Simulator(softmanip.Scene.load(str(root / "scenes" / "cable-finger.json")))


def cli_problem(err, option):
    """The problem of a CLI error line "softmanip: error: <option>: <problem>"."""
    line = err.strip().splitlines()[0]
    prefix = f"softmanip: error: {option}: "
    assert line.startswith(prefix), err
    return line[len(prefix):]


def python_problem(e, name):
    text = str(e.value)
    assert text.startswith(f"{name}: "), text
    return text[len(name) + 2:]


def test_tiny_timestep_is_named_as_the_cli_names_it(sim, run_cli):
    with pytest.raises(ValueError) as e:
        sim.simulate(steps=2, timestep=1e-200)
    assert "below 1e-150" in str(e.value)
    code, _, err, _ = run_cli("simulate", "default", "--steps", "2", "--timestep", "1e-200", output=False)
    assert code == 2
    assert python_problem(e, "timestep") == cli_problem(err, "--timestep")
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match=r"^timestep: must be a positive finite number"):
            sim.simulate(steps=1, timestep=bad)
    with pytest.raises(TypeError, match="^timestep: expected a real number, got complex"):
        sim.simulate(steps=1, timestep=0.01 + 1j)
    assert sim.last_positions.tolist() == sim.rest_positions.tolist()  # nothing was solved


def test_non_finite_or_huge_initial_state(sim):
    v0 = np.zeros((sim.num_nodes, 2))
    v0[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"^v0: value 8 \(node 3 y\) is not finite$"):
        sim.simulate(steps=1, v0=v0)
    with pytest.raises(ValueError, match=r"^v0: the kinetic energy scale"):
        sim.simulate(steps=1, v0=np.full((sim.num_nodes, 2), 1e100))
    x0 = sim.rest_positions.copy()
    x0[0, 0] = np.inf
    with pytest.raises(ValueError, match=r"^x0: value 1 \(node 0 x\) is not finite$"):
        sim.simulate(steps=1, x0=x0)
    with pytest.raises(ValueError, match=r"^x0: value 1 \(node 0 x\) is not finite$"):
        sim.statics(x0=x0)


def test_keyframes_as_the_cli_checks_its_file(sim, run_cli, tmp_path):
    u = np.zeros((2, 6))
    with pytest.raises(ValueError) as e:
        sim.simulate(u, steps=2, timestep=0.01, times=[0.0, 0.0])
    keys = tmp_path / "keys.json"
    keys.write_text(json.dumps([{"time": 0.0, "control": [0] * 6}, {"time": 0.0, "control": [0] * 6}]))
    code, _, err, _ = run_cli("simulate", "default", "--steps", "2", "--keyframes", keys, output=False)
    assert code == 2
    assert python_problem(e, "times[1]") == cli_problem(err, f"{keys}#/1/time")
    assert python_problem(e, "times[1]") == "times must increase: 0 follows 0 (keyframe 0)"
    with pytest.raises(ValueError, match=r"^times\[1\]: the time is not finite$"):  # not the control
        sim.simulate(u, steps=2, timestep=0.01, times=[0.0, np.nan])
    with pytest.raises(ValueError, match=r"^times\[1\]: times must increase: 0.01 follows 0.02"):
        sim.simulate(u, steps=2, timestep=0.01, times=[0.02, 0.01])
    with pytest.raises(ValueError, match=r"^u\[1\]: value 1 is not finite$"):
        sim.simulate(np.array([[0.0] * 6, [np.nan] + [0.0] * 5]), steps=2, timestep=0.01)
    with pytest.raises(ValueError, match=r"^times: expected 2 keyframe times"):
        sim.simulate(u, steps=2, timestep=0.01, times=[0.0, 0.01, 0.02])
    r = sim.simulate(u, steps=2, timestep=0.01, times=[0.0, 0.01])  # strictly increasing: fine
    assert r.frames.shape == (3, sim.num_nodes, 2)


def test_arrays_must_be_real(sim, finger):
    with pytest.raises(TypeError, match=r"^u: expected real numbers .* got complex numbers"):
        sim.statics(np.zeros(6) + 0.1j)
    with pytest.raises(TypeError, match=r"^u: expected real numbers"):
        sim.simulate(np.zeros(6, dtype=complex), steps=1)
    with pytest.raises(TypeError, match=r"^u\(t\): expected real numbers"):
        sim.simulate(lambda t: np.zeros(6, dtype=complex), steps=1)
    with pytest.raises(TypeError, match=r"^u: expected real numbers .* got a <U3 array"):
        sim.statics("abc")
    with pytest.raises(TypeError, match=r"^u: expected real numbers .* got a object array"):
        sim.statics([0.0, None, 0, 0, 0, 0])
    with pytest.raises(TypeError, match=r"^u: expected real numbers .* got booleans"):
        sim.statics([True] * 6)
    with pytest.raises(TypeError, match=r"^targets: expected real numbers"):
        finger.ik(targets=[[0.8 + 1j, 0.0]])
    with pytest.raises(TypeError, match=r"^x: expected real numbers"):
        sim.energy(sim.rest_positions.astype(complex))
    # Integer arrays are numbers.
    assert sim.energy(np.zeros((sim.num_nodes, 2), dtype=int)) is not None


def test_nan_positions_are_refused_not_differentiated(sim):
    x = sim.rest_positions.copy()
    x[5, 0] = np.nan
    for f in (sim.hessian, sim.gradient, sim.energy, sim.energy_densities, sim.cell_fields):
        with pytest.raises(ValueError, match=r"^x: value 11 \(node 5 x\) is not finite$"):
            f(x)
    with pytest.raises(ValueError, match=r"^x: .* is not finite$"):
        sim.check_derivatives(x)


def test_far_targets_are_refused_up_front_as_by_the_cli(finger, run_cli, root):
    with pytest.raises(ValueError) as e:
        finger.ik(targets=[[1e300, 0]])
    assert "target 1 x = 1e+300 lies beyond 1e+150" in str(e.value)
    code, _, err, _ = run_cli("ik", root / "scenes" / "cable-finger.json", "--targets", "1e300,0", output=False)
    assert code == 2
    assert python_problem(e, "targets") == cli_problem(err, "--targets")
    with pytest.raises(ValueError, match=r"^targets: target 1 y is not finite$"):
        finger.objective(targets=[[0.5, np.nan]])
    with pytest.raises(ValueError, match=r"^targets: expected 2 values \(2 per feature\), got 4$"):
        finger.objective_gradient(targets=[[0.5, 0.1], [0.2, 0.3]])
    code, _, err, _ = run_cli("ik", root / "scenes" / "cable-finger.json", "--targets", "0.5,0.1,0.2,0.3",
                              output=False)
    assert cli_problem(err, "--targets") == "expected 2 values (2 per feature), got 4"
    # A far but representable target is merely unreachable: not an error.
    r = finger.ik(targets=[[50.0, 0.0]], max_iterations=5)
    assert not r.reachable and np.isfinite(r.objective)


def test_thread_counts_are_bounded_as_the_cli_bounds_them(run_cli):
    with pytest.raises(ValueError) as e:
        softmanip.set_blas_threads(10**6)
    code, _, err, _ = run_cli("statics", "default", "--threads", "1000000", output=False)
    assert code == 2
    assert python_problem(e, "threads") == cli_problem(err, "--threads") == "must be between 1 and 1024, got 1000000"
    for bad in (0, -3):
        with pytest.raises(ValueError, match=r"^threads: must be between 1 and 1024"):
            softmanip.set_blas_threads(bad)
    with pytest.raises(ValueError, match=r"^threads: must be between 1 and 1024, got 10{30}$"):
        softmanip.set_blas_threads(10**30)
    for bad in (True, 2.0, "2"):
        with pytest.raises(TypeError, match=r"^threads: expected an int"):
            softmanip.set_blas_threads(bad)


def test_control_words_match_the_cli(finger, sim, run_cli, root):
    with pytest.raises(ValueError) as e:
        sim.statics([0.0, 1.0])
    code, _, err, _ = run_cli("statics", "default", "--control", "0,1", output=False)
    assert code == 2
    assert python_problem(e, "u") == cli_problem(err, "--control")
    # A translation the mesh's coordinates cannot resolve: check_control_scales, in both.
    with pytest.raises(ValueError) as e:
        sim.statics([1e14, 0, 0, 0, 0, 0])
    code, _, err, _ = run_cli("statics", "default", "--control", "1e14,0,0,0,0,0", output=False)
    assert code == 2
    assert python_problem(e, "u") == cli_problem(err, "--control")


def test_counts_and_tolerances(finger, sim):
    with pytest.raises(ValueError, match=r"^max_iterations: must be positive, got 0$"):
        finger.ik(max_iterations=0)
    with pytest.raises(ValueError, match=r"^tolerance: must be a positive finite number, got nan$"):
        finger.ik(tolerance=float("nan"))
    with pytest.raises(ValueError, match=r"^fd_step: must be a positive finite number, got -1$"):
        finger.objective_gradient(path="fd-objective", fd_step=-1.0)
    with pytest.raises(ValueError, match=r"^regularize: the weight must be non-negative, got -1$"):
        finger.ik(regularize=-1.0)
    with pytest.raises(ValueError, match=r"^newton_tolerance: must be a positive finite number, got 0$"):
        sim.newton_tolerance = 0.0
    with pytest.raises(ValueError, match=r"^step: must be a positive finite number"):
        sim.check_derivatives(step=0.0)
    with pytest.raises(TypeError, match=r"^steps: expected an integer"):
        sim.simulate(steps="3")
    with pytest.raises(ValueError, match=r"^steps: expected an integer, got 2.5$"):
        sim.simulate(steps=2.5)
