"""Errors: ValueError with the CLI's messages, SolveError with the last good state, no crash."""

import numpy as np
import pytest

import softmanip


@pytest.fixture
def sim():
    return softmanip.Simulator(softmanip.Scene.default())


def test_control_length_and_bounds(sim, root, run_cli):
    with pytest.raises(ValueError, match=r"^u: expected 6 values \(3 per handle\), got 2$"):
        sim.statics([0.0, 1.0])
    finger = softmanip.Simulator(softmanip.Scene.load(str(root / "scenes" / "cable-finger.json")))
    with pytest.raises(ValueError) as e:
        finger.statics([40.0])
    # The CLI's --control message, with the argument's name in front.
    code, _, err, _ = run_cli("statics", root / "scenes" / "cable-finger.json", "--control=40", output=False)
    assert code == 2
    assert str(e.value).replace("u: ", "", 1) == err.strip().replace("softmanip: error: --control: ", "", 1)
    with pytest.raises(ValueError):
        sim.statics([np.nan] * 6)


def test_bad_shapes_and_names(sim):
    with pytest.raises(ValueError, match=r"x: expected shape \(90, 2\) or \(180,\), got \(3, 3\)"):
        sim.energy(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="unknown gradient path 'magic'; expected one of: fd-objective"):
        sim.objective_gradient(path="magic")
    with pytest.raises(ValueError, match="unknown method 'newton'"):
        sim.ik(method="newton")
    with pytest.raises(ValueError, match="targets"):
        sim.ik(targets=[[0.0, 0.0]])
    with pytest.raises(ValueError, match="unknown energy term"):
        sim.energy(sim.rest_positions, terms=["kinetic"])
    with pytest.raises(ValueError, match="gauss-newton cannot use it"):
        sim.ik(regularize=1.0, regularizer="elastic", method="gauss-newton")
    with pytest.raises(ValueError):
        sim.simulate(steps=0)
    with pytest.raises(ValueError):
        sim.simulate(np.zeros((2, 5)), steps=3)
    with pytest.raises(TypeError):
        softmanip.Simulator("default")
    with pytest.raises(ValueError, match="u: expected a 1-D array of numbers"):
        sim.statics(np.zeros((2, 3)))
    with pytest.raises(TypeError, match="u: expected real numbers"):
        sim.statics("abc")


def test_scene_without_features(root):
    s = softmanip.Simulator(softmanip.Scene.load(str(root / "scenes" / "tip-load.json")))
    if not len(s.scene.features):
        with pytest.raises(ValueError, match="no features"):
            s.ik()


def test_a_body_nothing_holds_is_refused_as_by_the_cli(run_cli, tmp_path):
    text = '{"mesh": {"vertices": [[0, 0], [1, 0], [0, 1]], "triangles": [[0, 1, 2]]}}'
    s = softmanip.Simulator(softmanip.Scene.from_json(text))
    for call in (s.statics, s.dxdu):
        with pytest.raises(ValueError, match="/handles: the body is not held"):
            call()
    scene = tmp_path / "free.json"
    scene.write_text(text)
    code, _, err, _ = run_cli("statics", str(scene), output=False)
    assert code == 2 and "/handles: the body is not held" in err


def test_failed_statics_raises_solve_error_with_last_good_state(sim):
    good = sim.statics([0.01, 0, 0, 0, 0, 0])
    sim.newton_max_iterations = 1
    with pytest.raises(softmanip.SolveError) as e:
        sim.statics([0.3, 0.2, -0.3, -0.2, 2.0, -2.0])
    err = e.value
    assert isinstance(err, RuntimeError)
    assert str(err).startswith("statics: ")
    assert np.array_equal(err.positions, good.positions)
    assert err.report["converged"] is False and err.report["iterations"] >= 1
    # The simulator is still usable, and still warm-starts from the last good state.
    sim.newton_max_iterations = 100
    assert sim.statics([0.01, 0, 0, 0, 0, 0]).iterations == 0


def test_failed_simulation_step(sim):
    sim.newton_max_iterations = 1
    with pytest.raises(softmanip.SolveError) as e:
        sim.simulate([0.3, 0.3, -0.3, 0.3, 3.0, -3.0], steps=5, timestep=0.05)
    err = e.value
    assert err.step >= 1 and err.positions.shape == (90, 2)
    assert err.frames.shape[0] == err.step
    assert np.array_equal(err.frames[-1], err.positions)


def test_failed_gradient_statics(sim):
    sim.newton_max_iterations = 1
    with pytest.raises(softmanip.SolveError):
        sim.objective_gradient([0.3, 0.2, -0.3, -0.2, 2.0, -2.0])
    with pytest.raises(softmanip.SolveError):
        sim.dxdu([0.3, 0.2, -0.3, -0.2, 2.0, -2.0])


def test_render_errors(sim, tmp_path):
    r = sim.statics()
    with pytest.raises(ValueError, match="--output"):
        softmanip.render(r, str(tmp_path / "x.bmp"))
    with pytest.raises(ValueError):
        softmanip.render(r, str(tmp_path / "missing-dir" / "x.png"))
    with pytest.raises(TypeError):
        softmanip.render(object(), str(tmp_path / "x.png"))


def test_garbage_never_crashes(sim):
    for bad in [None, 3, "x", [[1, 2], [3]], np.zeros(0), np.zeros((90, 3)), {"a": 1}]:
        with pytest.raises((ValueError, TypeError)):
            sim.energy(bad)
    with pytest.raises((ValueError, TypeError)):
        softmanip.Scene.from_dict([1, 2, 3])
    with pytest.raises(ValueError):
        softmanip.Scene.from_json("[]")


def test_out_of_memory_in_the_factorization_raises_memory_error(tmp_path):
    # A 1000 x 501 bar (999000 triangles) with 600 MB of address space left: the factorization
    # runs out of memory. The binding raises MemoryError with the memory the factorization needs, not
    # a SolveError about definiteness. A child process, so the limit stays there.
    import os
    import subprocess
    import sys

    script = (
        "import resource, softmanip\n"
        "scene = softmanip.Scene.from_dict({'mesh': {'bar': {'columns': 1000, 'rows': 501}}})\n"
        "sim = softmanip.Simulator(scene)\n"
        "mapped = int(open('/proc/self/statm').read().split()[0]) * resource.getpagesize()\n"
        "limit = mapped + 600 * 2**20  # room for the analysis, not for the 1.2 GB factor\n"
        "resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
        "try:\n"
        "    sim.statics()\n"
        "    print('solved')\n"
        "except MemoryError as e:\n"
        "    print('MemoryError:', e)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("MemoryError: out of memory: the factorization needs about"), done.stdout
