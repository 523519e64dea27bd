"""Ctrl-C during a long solve: KeyboardInterrupt within one Newton iteration (the solve polls for
signals between iterations), the Simulator's state unchanged, and the next solve works.

SIGINT is sent to the main thread by a timer thread once the solve has run a while. The latency
(signal sent to KeyboardInterrupt caught) is printed; the bound asserted is lenient, 1 s or two
Newton iterations of the solve if longer (timed on a warm-up solve), so that Debug and sanitizer
builds pass too; in a Release build it is a few milliseconds (docs/python.md, "Ctrl-C")."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import softmanip

DELAY = 0.5  # seconds of solving before the signal


@pytest.fixture(autouse=True)
def default_sigint_handler():
    # KeyboardInterrupt is what Python's own handler raises; make sure it is installed.
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def interrupt_after(delay):
    """Sends SIGINT to the main thread after `delay` seconds; returns (timer, sent-time holder)."""
    sent = {}
    main = threading.main_thread().ident

    def fire():
        sent["t"] = time.perf_counter()
        signal.pthread_kill(main, signal.SIGINT)

    timer = threading.Timer(delay, fire)
    return timer, sent


def interrupted(solve, delay=DELAY):
    """Runs solve() with SIGINT arriving after `delay` s; returns the latency in seconds."""
    timer, sent = interrupt_after(delay)
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            solve()
        caught = time.perf_counter()
    finally:
        timer.cancel()
    assert "t" in sent, f"the solve ended after {time.perf_counter() - start:.2f} s, before the signal"
    latency = caught - sent["t"]
    print(f"\n{solve.__name__}: KeyboardInterrupt {latency * 1e3:.1f} ms after SIGINT")
    out = os.environ.get("SOFTMANIP_OUT", "/tmp")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "interrupt-latency.txt"), "a") as f:
        f.write(f"{solve.__name__} {latency * 1e3:.2f} ms\n")
    return latency


def bound(warmup_seconds, iterations):
    """The latency allowed: 1 s, or two iterations of the warm-up solve when they take longer."""
    return max(1.0, 2.0 * warmup_seconds / max(1, iterations))


def timed(solve):
    start = time.perf_counter()
    r = solve()
    return r, time.perf_counter() - start


def bar(columns, rows):
    return softmanip.Scene.from_dict({"mesh": {"bar": {"length": 1.0, "height": 0.1, "columns": columns,
                                                        "rows": rows}}})


def test_simulate_is_interrupted_and_keeps_its_state():
    sim = softmanip.Simulator(bar(40, 5))
    u = np.zeros(sim.num_controls)
    u[-2] = 0.05
    warm, seconds = timed(lambda: sim.statics(u))
    before = sim.last_positions.copy()

    def simulate():  # ~20 s uninterrupted in a Release build
        sim.simulate(lambda t: u * np.sin(40 * t), steps=60000, timestep=1e-3)

    assert interrupted(simulate) < bound(seconds, warm.iterations)
    assert np.array_equal(sim.last_positions, before)
    r = sim.simulate(u, steps=3, timestep=1e-3)  # the next solve works
    assert r.frames.shape[0] == 4 and np.all(np.isfinite(r.frames))


def test_ik_is_interrupted_and_keeps_its_state(root):
    sim = softmanip.Simulator(bar(200, 20))
    warm, seconds = timed(lambda: sim.statics(np.full(sim.num_controls, 0.01)))  # analysis done
    before = sim.last_positions.copy()
    targets = np.asarray(sim.scene.targets) + [[0.0, -0.3], [0.0, 0.4]]

    def ik():  # first-order steps on a 4000-node bar: ~110 iterations, ~3 s uninterrupted in Release
        sim.ik(targets=targets, method="gradient-descent", max_iterations=100000, tolerance=1e-300)

    assert interrupted(ik, delay=0.3) < bound(seconds, warm.iterations)
    assert np.array_equal(sim.last_positions, before)
    r = sim.ik(targets=targets, method="gauss-newton", max_iterations=3)
    assert np.all(np.isfinite(r.control))


def test_statics_is_interrupted_and_keeps_its_state():
    sim = softmanip.Simulator(bar(200, 20))
    u = np.zeros(sim.num_controls)
    u[-3] = 0.01
    warm, seconds = timed(lambda: sim.statics(u))  # the symbolic analysis, done once
    before = sim.last_positions.copy()
    twist = np.zeros(sim.num_controls)
    twist[-1] = 10.0  # the right handle turned by 10 rad: ~900 Newton iterations in automatic load steps
    sim.newton_max_iterations = 100000

    def statics():  # ~20 s uninterrupted in a Release build
        sim.statics(twist, warm_start=False)

    assert interrupted(statics) < bound(seconds, warm.iterations)
    assert np.array_equal(sim.last_positions, before)
    assert sim.statics(u).converged  # the next solve works


def test_solves_off_the_main_thread_are_not_polled():
    # A Simulator on another thread solves as before (signals go to the main thread only).
    sim = softmanip.Simulator(softmanip.Scene.default())
    out = []
    t = threading.Thread(target=lambda: out.append(sim.statics(np.full(6, 0.01)).converged))
    t.start()
    t.join()
    assert out == [True]
