"""Scenes, Simulators and results pickle (a Scene through its JSON), so they can go to worker
processes; the parts of a scene alone refuse with a pointer to Scene.to_json()."""

import pickle

import numpy as np
import pytest

import softmanip


@pytest.fixture
def finger(root):
    return softmanip.Scene.load(str(root / "scenes" / "cable-finger.json"))


def roundtrip(obj):
    return pickle.loads(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


def test_scene_pickles_through_its_json(finger, explicit_scene_dict):
    for scene in (finger, softmanip.Scene.default(), softmanip.Scene.from_dict(explicit_scene_dict)):
        copy = roundtrip(scene)
        assert isinstance(copy, softmanip.Scene)
        assert copy.to_json() == scene.to_json()
        assert np.array_equal(copy.rest_positions, scene.rest_positions)
    assert pickle.loads(pickle.dumps(finger, protocol=2)).to_json() == finger.to_json()


def test_simulator_and_statics_result(finger):
    sim = softmanip.Simulator(finger)
    sim.newton_tolerance = 1e-10
    r = sim.statics([12.0])
    copy = roundtrip(r)
    assert isinstance(copy, softmanip.StaticsResult)
    assert np.array_equal(copy.positions, r.positions) and np.array_equal(copy.control, r.control)
    assert (copy.converged, copy.iterations, copy.energy, copy.message) == (r.converged, r.iterations, r.energy,
                                                                           r.message)
    s2 = copy.simulator
    assert isinstance(s2, softmanip.Simulator) and s2 is not sim
    assert s2.newton_tolerance == 1e-10
    assert np.array_equal(s2.last_positions, sim.last_positions)  # the warm start travels too
    # The rebuilt simulator solves as the original (same scene, same warm start).
    assert np.array_equal(s2.statics([10.0]).positions, sim.statics([10.0]).positions)
    assert softmanip.plot(copy) is not None


def test_simulation_and_ik_results(finger):
    sim = softmanip.Simulator(finger)
    s = sim.simulate([5.0], steps=3, timestep=0.01)
    c = roundtrip(s)
    assert isinstance(c, softmanip.SimulationResult)
    assert np.array_equal(c.frames, s.frames) and c.kinetic_energy == s.kinetic_energy
    ik = sim.ik(targets=[[0.85, -0.3]])
    c = roundtrip(ik)
    assert isinstance(c, softmanip.IkResult)
    assert np.array_equal(c.control, ik.control) and c.objective == ik.objective
    assert c.history_detail == ik.history_detail and c.active_bounds == ik.active_bounds
    assert c.simulator.scene.to_json() == finger.to_json()


def test_solve_error_keeps_its_state():
    e = softmanip.SolveError("statics: did not converge", positions=np.ones((3, 2)), report={"iterations": 7},
                             step=4)
    c = roundtrip(e)
    assert str(c) == str(e) and c.step == 4 and c.report == {"iterations": 7}
    assert np.array_equal(c.positions, e.positions)


def test_parts_of_a_scene_name_to_json(finger):
    for part in (finger.handles[0], finger.material, finger.cables[0], finger.features[0], finger.handles):
        with pytest.raises(TypeError, match=r"cannot be pickled on its own: .*Scene\.to_json\(\)"):
            pickle.dumps(part)


def test_objects_go_to_dask_workers(finger):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        def solve(scene, target):
            import os

            return softmanip.Simulator(scene).ik(targets=[target]), os.getpid()

        r, pid = client.submit(solve, finger, [0.85, -0.3], pure=False).result(timeout=120)
    import os

    assert pid != os.getpid()
    assert isinstance(r, softmanip.IkResult) and r.converged
    here = softmanip.Simulator(finger).ik(targets=[[0.85, -0.3]])
    assert np.array_equal(r.control, here.control)  # bitwise the same in the worker


@pytest.mark.parametrize("name", ["bracket-outline", "cable-cavity", "plate-holes", "pneumatic-actuator", "ring",
                                  "three-handles", "tip-load", "vertical-targets"])
def test_every_example_scene_pickles(root, name):
    # Meshed outlines and .msh files too: the JSON carries the explicit mesh.
    scene = softmanip.Scene.load(str(root / "scenes" / f"{name}.json"))
    assert roundtrip(scene).to_json() == scene.to_json()
