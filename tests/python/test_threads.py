"""Two Simulators on two threads: the GIL is released and the answers are bitwise those of one thread."""

import threading
import time

import numpy as np

import softmanip


def workload(sim):
    """A fixed sequence of warm-started solves, gradients and an IK run."""
    out = []
    rng = np.random.default_rng(7)
    for _ in range(6):
        u = 0.05 * rng.standard_normal(6)
        r = sim.statics(u)
        out.append(r.positions.copy())
        out.append(sim.objective_gradient(u, [[0.3, 0.6], [0.7, 0.4]]))
        out.append(sim.dxdu(u))
    ik = sim.ik(targets=[[0.2, 0.55], [0.8, 0.5]])
    out += [ik.control, ik.positions, ik.history]
    out.append(sim.simulate(np.full(6, 0.01), steps=3).frames)
    return out


def test_two_threads_bitwise_equal_to_one():
    scene = softmanip.Scene.default()
    reference = workload(softmanip.Simulator(scene))
    results = [None, None]
    errors = []

    def run(k):
        try:
            results[k] = workload(softmanip.Simulator(scene))
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for res in results:
        assert len(res) == len(reference)
        for a, b in zip(res, reference):
            assert a.shape == b.shape and a.dtype == b.dtype
            assert a.tobytes() == b.tobytes()


def test_solves_release_the_gil():
    """While a long solve runs on another thread, Python code keeps running on this one."""
    scene = softmanip.Scene.from_dict({"mesh": {"bar": {"length": 1, "height": 0.1, "columns": 240, "rows": 16}}})
    sim = softmanip.Simulator(scene)
    done = threading.Event()

    def solve():
        sim.statics([0.2, 0.1, -0.2, 0.0, 0.5, -0.5], warm_start=False)
        done.set()

    t = threading.Thread(target=solve)
    start = time.perf_counter()
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    # With the GIL held for the whole solve this loop could not tick in the meantime.
    assert elapsed > 0.05
    assert ticks >= 10


def test_shared_simulator_serializes():
    sim = softmanip.Simulator(softmanip.Scene.default())
    u = np.array([0.1, 0.05, -0.1, 0, 0.3, -0.2])
    expected = softmanip.Simulator(softmanip.Scene.default()).statics(u).positions
    out = []

    def run():
        for _ in range(20):
            out.append(sim.statics(u, warm_start=False).positions)

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(out) == 40 and all(np.array_equal(p, expected) for p in out)
