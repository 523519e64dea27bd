"""dO/du of every gradient path against central finite differences of O(u) computed here."""

import numpy as np
import pytest

import softmanip


def fd_gradient(sim, u, targets, h=1e-6, **kw):
    g = np.zeros_like(u)
    for k in range(len(u)):
        e = np.zeros_like(u)
        e[k] = h
        g[k] = (sim.objective(u + e, targets, **kw) - sim.objective(u - e, targets, **kw)) / (2 * h)
    return g


@pytest.fixture
def default_sim():
    sim = softmanip.Simulator(softmanip.Scene.default())
    sim.newton_tolerance = 1e-12
    sim.newton_polish_iterations = 2
    return sim


@pytest.mark.parametrize("path", softmanip.GRADIENT_PATHS)
def test_default_scene_paths(default_sim, path):
    u = np.array([0.05, 0.02, -0.03, 0.01, 0.2, -0.1])
    targets = np.array([[0.3, 0.6], [0.7, 0.4]])
    fd = fd_gradient(default_sim, u, targets)
    g = default_sim.objective_gradient(u, targets, path=path)
    assert g.shape == (6,) and g.dtype == np.float64
    assert np.linalg.norm(g - fd) <= 1e-5 * np.linalg.norm(fd)


@pytest.mark.parametrize("path", ["adjoint", "analytic", "fd-objective"])
def test_regularized(default_sim, path):
    u = np.array([0.05, 0.02, -0.03, 0.01, 0.2, -0.1])
    targets = [[0.5, 0.75], [0.5, 0.25]]
    fd = fd_gradient(default_sim, u, targets, regularize=1.0)
    g = default_sim.objective_gradient(u, targets, path=path, regularize=1.0)
    assert np.linalg.norm(g - fd) <= 1e-5 * np.linalg.norm(fd)


@pytest.mark.parametrize("scene, u", [("cable-finger", [8.0]), ("cable-cavity", None)])
def test_actuator_scenes(root, scene, u):
    sim = softmanip.Simulator(softmanip.Scene.load(str(root / "scenes" / f"{scene}.json")))
    sim.newton_tolerance = 1e-12
    sim.newton_polish_iterations = 2
    u = np.asarray(sim.scene.control if u is None else u, dtype=float)
    u = u + 0.1 * (sim.upper_bounds - u > 0.1)  # off the lower bounds, so both FD sides are valid
    targets = sim.scene.targets + 0.05
    fd = fd_gradient(sim, u, targets)
    for path in ["adjoint", "analytic", "analytic_dOdx", "solve_dxdu"]:
        g = sim.objective_gradient(u, targets, path=path)
        assert np.linalg.norm(g - fd) <= 1e-5 * np.linalg.norm(fd), path


def test_adjoint_equals_jacobian_transpose(default_sim):
    u = np.array([0.05, 0.02, -0.03, 0.01, 0.2, -0.1])
    sim = default_sim
    targets = np.array([[0.3, 0.6], [0.7, 0.4]])
    x = sim.statics(u).positions
    J = sim.dxdu(u)
    # dO/dx for node features: residual of each feature on its node's two rows.
    dOdx = np.zeros(180)
    for f, (feat, t) in enumerate(zip(sim.scene.features, targets)):
        i = feat.nodes[0]
        dOdx[2 * i:2 * i + 2] = x[i] - t
    assert np.allclose(J.T @ dOdx, sim.objective_gradient(u, targets), rtol=1e-9, atol=1e-14)
