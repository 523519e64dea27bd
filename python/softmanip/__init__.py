"""softmanip: 2D soft-body FEM statics, dynamics and manipulation (inverse kinematics) from Python.

    import softmanip
    scene = softmanip.Scene.load("scenes/cable-finger.json")
    sim = softmanip.Simulator(scene)
    r = sim.statics([10.0])          # r.positions: (N, 2) float64
    ik = sim.ik(targets=[[0.8, -0.2]])
    softmanip.plot(ik)               # matplotlib Axes

Positions are (N, 2) float64 arrays (node i in row i); controls, gradients and targets are numpy
arrays. Bad input raises ValueError with the same message (and JSON path) as the command-line
tool, the argument named by its keyword ("timestep: ..." where the CLI says "--timestep: ..."); an
array of complex numbers, strings or objects raises TypeError. A failed solve raises SolveError
carrying the last good state. Every solve releases the GIL, and Ctrl-C interrupts a solve on the
main thread (KeyboardInterrupt; the Simulator keeps its state). Scenes, Simulators and results
pickle (a Scene through its JSON, Scene.to_json()). See docs/python.md for the full reference.
"""

import json as _json
import numbers as _numbers

import numpy as _np

from . import _core
from ._core import (Cable, Cavity, Feature, Handle, Load, Material, StaticsResult, blas_threads,
                    material_models, material_parameters, set_blas_threads)
from ._errors import SolveError
from ._results import DerivativeCheck, IkResult, SimulationResult
from ._core import output_formats  # the formats result.write(path) picks from

__all__ = [
    "Scene", "Simulator", "SolveError", "StaticsResult", "SimulationResult", "IkResult", "DerivativeCheck",
    "Material", "Handle", "Cable", "Cavity", "Feature", "Load", "check_derivatives", "render", "plot",
    "set_blas_threads", "blas_threads", "material_models", "material_parameters", "GRADIENT_PATHS", "IK_METHODS",
]
__all__.append("output_formats")
__version__ = "0.1.0"

#: The six ways to compute dO/du (Simulator.objective_gradient's ``path``).
GRADIENT_PATHS = ("fd-objective", "fd-pieces", "analytic-dOdx", "solve-dxdu", "analytic", "adjoint")
#: The optimizers of Simulator.ik.
IK_METHODS = ("gauss-newton", "gradient-descent", "lbfgs")

Scene = _core.Scene


def _real(value, name):
    """``value`` as a float64 array, refusing what numpy would silently convert: complex numbers
    (the imaginary part dropped), strings, booleans, objects (TypeError naming ``name``)."""
    a = _np.asarray(value)
    if a.dtype.kind not in "fiu":
        what = {"c": "complex numbers (the imaginary part would be lost)", "b": "booleans"}.get(
            a.dtype.kind, f"a {a.dtype} array")
        raise TypeError(f"{name}: expected real numbers (an integer or floating-point array), got {what}")
    return a.astype(float, copy=False)


def _real_scalar(value, name):
    """A real number (int or float, numpy's included); TypeError otherwise (a str, a complex)."""
    if isinstance(value, (bool, _np.bool_)) or not isinstance(value, _numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__}")
    return float(value)


def _count(value, name):
    """An integer count: an int, or a float with an integral value (10.0); TypeError otherwise."""
    if isinstance(value, (bool, _np.bool_)) or not isinstance(value, _numbers.Real):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if isinstance(value, _numbers.Integral):
        return int(value)
    if not (_np.isfinite(value) and float(value).is_integer()):
        raise ValueError(f"{name}: expected an integer, got {value!r}")
    return int(value)


def _unpicklable(self, *args):
    raise TypeError(f"softmanip.{type(self).__name__} cannot be pickled on its own: pickle the Scene that holds "
                    f"it (a Scene pickles through its JSON, Scene.to_json(); Scene.from_json reads it back)")


# The parts of a scene are views into it (edited in place); a Scene, a Simulator and the results
# pickle, the parts alone do not.
for _cls in (Material, Handle, Cable, Cavity, Feature, Load, _core.HandleList, _core.CableList,
             _core.CavityList, _core.LoadList, _core.FeatureList):
    _cls.__reduce_ex__ = _unpicklable
    _cls.__reduce__ = _unpicklable
del _cls


def _scene_from_dict(d):
    """A scene from a dict in the scene format (docs/scene-format.md), parsed by the library's
    parser: errors are ValueError naming the JSON path ("/handles/1/nodes: ...")."""
    if not isinstance(d, dict):
        raise ValueError("Scene.from_dict: expected a dict in the scene format")
    try:
        text = _json.dumps(d, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"Scene.from_dict: not representable as JSON ({e})") from None
    return _core.Scene.from_json(text)


def _scene_to_dict(self):
    """The scene as a dict in the scene format (explicit vertices/triangles, handle node lists);
    Scene.from_dict(scene.to_dict()) is an equal scene."""
    return _json.loads(self.to_json())


Scene.from_dict = staticmethod(_scene_from_dict)
Scene.to_dict = _scene_to_dict


def _as_terms(terms):
    if terms is None or isinstance(terms, str):
        return None if terms is None else [terms]
    return list(terms)


class Simulator(_core.Simulator):
    """A scene made solver-ready: keeps the model, the Hessian pattern and its symbolic analysis,
    the factorization and the last equilibrium (warm start) between calls.

    Simulator(scene) validates a snapshot of the scene (later edits of ``scene`` do not change the
    simulator) and raises ValueError with the scene's JSON path on a problem.

    Every solve releases the GIL. Distinct Simulators are independent and may run on different
    threads at once, with bitwise the same results as one after the other; calls on one Simulator
    from several threads are serialized by its lock.

    Methods: statics, simulate, objective, objective_gradient, dxdu, energy, gradient, hessian, ik,
    check_derivatives, reset. ``u`` arguments default to the scene's control.
    """

    # statics(u=None, *, x0=None, warm_start=True) is the extension's own method (no Python layer).

    def __reduce__(self):
        # A Simulator travels as its scene (through the scene's JSON) and settings; the copy builds
        # its own model and factorization on unpickling and starts from the same warm start.
        settings = (self.warm_start, self.newton_tolerance, self.newton_max_iterations,
                    self.newton_polish_iterations)
        return (_rebuild_simulator, (type(self), self.scene, settings, _np.asarray(self.last_positions)))

    def simulate(self, u=None, steps=1, timestep=None, *, times=None, x0=None, v0=None):
        """Implicit Euler from x0 (default: rest) and v0 (default: 0), ``steps`` steps of ``timestep``
        (default: the scene's).

        u: a constant control (1-D); a callable ``u(t)`` returning the control at time t (step k
        uses u(k*h), the end of the step); or a 2-D array of keyframes (K, m), linearly interpolated
        (held constant outside) at ``times`` (K,), finite and strictly increasing as in the CLI's
        --keyframes file, by default spread evenly over [0, steps*h]. x0, v0: (N, 2), finite.
        Returns a SimulationResult; raises SolveError (with step, frames and velocities) if a step fails.
        """
        steps = _count(steps, "steps")
        if steps < 1:
            raise ValueError(f"steps: must be at least 1, got {steps}")
        h = self.scene.timestep if timestep is None else _real_scalar(timestep, "timestep")
        self._check_timestep(h)  # before h makes keyframe times (a NaN h would blame them)
        t = h * _np.arange(1, steps + 1)
        m = self.num_controls
        if callable(u):
            U = _np.array([_real(u(tk), "u(t)").reshape(-1) for tk in t], dtype=float).reshape(steps, -1)
        else:
            a = _real(self.scene.control if u is None else u, "u")
            if a.ndim <= 1:
                U = _np.tile(a.reshape(1, -1), (steps, 1))
            elif a.ndim == 2:
                K = a.shape[0]
                kt = _np.linspace(0.0, steps * h, K) if times is None else _real(times, "times")
                if kt.ndim != 1:
                    raise ValueError(f"times: expected a 1-D array of {K} keyframe times, got shape {kt.shape}")
                if a.shape[1] != m:
                    raise ValueError(f"u: keyframes must have {m} columns (one per control), got {a.shape[1]}")
                # The CLI's --keyframes rules: finite, strictly increasing times; controls checked.
                self._check_keyframes(kt, a)
                U = _np.column_stack([_np.interp(t, kt, a[:, j]) for j in range(m)]) if m else _np.zeros((steps, 0))
            else:
                raise ValueError("u: expected a control, a callable of time or a 2-D array of keyframes")
        d = self._simulate(U, h, x0, v0)
        return SimulationResult(times=h * _np.arange(steps + 1), frames=d["frames"], controls=U,
                                velocities=d["velocities"], iterations=d["iterations"],
                                kinetic_energy=d["kinetic_energy"], timestep=h, simulator=self)

    def objective(self, u=None, targets=None, *, regularize=None, regularizer=None):
        """O(u) = 1/2 sum_f |s_f(x*(u)) - t_f|^2 + R(x*(u)) at the equilibrium x*(u).
        targets: (F, 2) (default: the scene's); regularize: weight w (True: the default weight,
        None: the scene's); regularizer: 'rigidity' or 'elastic'."""
        value, _ = self._objective(u, targets, regularize, regularizer)
        return value

    def objective_gradient(self, u=None, targets=None, path="adjoint", *, regularize=None, regularizer=None,
                           fd_step=None):
        """dO/du (1-D, length m) by one of the six paths: 'fd-objective', 'fd-pieces',
        'analytic-dOdx', 'solve-dxdu', 'analytic', 'adjoint' (underscores also accepted).
        The finite-difference paths use fd_step (default: the scene's ik.fd_step)."""
        return self._objective_gradient(u, targets, path, regularize, regularizer, fd_step)

    def dxdu(self, u=None):
        """The equilibrium's Jacobian dx*/du, a (2N, m) float64 array (Fortran order, no copy)."""
        return self._dxdu(u)

    def energy(self, x, u=None, *, terms=None):
        """E(x; u) (float; +inf if a triangle is inverted). x: (N, 2) or (2N,). terms: a subset of
        'elastic', 'pins', 'external', 'actuators' (default all)."""
        return self._energy(x, u, _as_terms(terms))

    def gradient(self, x, u=None, *, terms=None):
        """grad_x E(x; u), a (2N,) array (stacked: node i at 2i, 2i+1)."""
        return self._gradient(x, u, _as_terms(terms))

    def hessian(self, x, u=None, *, project_psd=False, terms=None):
        """The Hessian of E at x as a scipy.sparse.csc_matrix (2N x 2N, full symmetric, built from
        the library's lower triangle; a copy). project_psd: project each element onto the PSD cone."""
        import scipy.sparse as sp

        data, indices, indptr = self._hessian(x, u, project_psd, _as_terms(terms))
        n = 2 * self.num_nodes
        lower = sp.csc_matrix((data, indices, indptr), shape=(n, n))
        full = (lower + lower.T - sp.diags(lower.diagonal())).tocsc()
        full.sort_indices()
        return full

    def ik(self, targets=None, method=None, regularize=None, *, regularizer=None, gradient=None,
           max_iterations=None, tolerance=None, u0=None, x0=None, continuation=None):
        """Inverse kinematics: controls u (within their bounds) that bring the features to targets.

        targets: (F, 2) (default the scene's); method: 'gauss-newton', 'gradient-descent', 'lbfgs'
        (default the scene's ik.method); regularize: weight (True: the default weight 1, None: the
        scene's); regularizer: 'rigidity' | 'elastic'; gradient: the dO/du path of the first-order
        methods; u0 (default the scene's control), x0 (default rest) as in the CLI.
        Returns an IkResult (control, positions, objective, converged, reachable, history,
        active_bounds, ...). Unreachable targets and the iteration limit are not errors.
        """
        d = self._ik(targets, method, gradient, regularize, regularizer, max_iterations, tolerance, u0, x0,
                     continuation)
        d["history"] = _np.asarray(d["history"], dtype=float)
        return IkResult(simulator=self, **d)

    def check_derivatives(self, x=None, u=None, *, step=None, tolerance=1e-5, max_dofs=400, terms=None):
        """Central finite differences of E against grad E, of grad E against the Hessian and
        d(grad E)/du, per term and in total, at x (default rest). step: the finite-difference step
        [length]; None: 1e-4 times the mean element size. Returns [DerivativeCheck]."""
        if step is not None:
            step = _real_scalar(step, "step")
            if step == 0.0:
                raise ValueError("step: must be a positive finite number, got 0 (None: automatic)")
        step = 0.0 if step is None else step
        rows = self._check_derivatives(x, u, step, _real_scalar(tolerance, "tolerance"), _count(max_dofs, "max_dofs"),
                                       _as_terms(terms))
        return [DerivativeCheck(**r) for r in rows]

    def __repr__(self):
        return f"Simulator({self.num_nodes} nodes, {self.num_controls} controls)"


def _rebuild_simulator(cls, scene, settings, last_positions):
    sim = cls(scene)
    sim.warm_start, sim.newton_tolerance, sim.newton_max_iterations, sim.newton_polish_iterations = settings
    sim._set_last_positions(last_positions)
    return sim


def _resolve(obj):
    """(simulator, positions, control) of a result, a Simulator (rest, scene control) or a Scene."""
    if isinstance(obj, _core.Scene):
        obj = Simulator(obj)
    if isinstance(obj, _core.Simulator):
        return obj, obj.rest_positions, obj.scene.control
    sim = getattr(obj, "simulator", None)
    if sim is None:
        raise TypeError("expected a result of a Simulator (statics, simulate, ik), a Simulator or a Scene")
    return sim, obj.positions, obj.control


def check_derivatives(target, x=None, u=None, *, step=None, tolerance=1e-5, max_dofs=400, terms=None):
    """Derivative checks (see Simulator.check_derivatives) of a Scene, a Simulator or at a result's
    state (then x and u default to the result's positions and control)."""
    if isinstance(target, (_core.Scene, _core.Simulator)):
        sim = Simulator(target) if isinstance(target, _core.Scene) else target
    else:
        sim, rx, ru = _resolve(target)
        x = rx if x is None else x
        u = ru if u is None else u
    return Simulator.check_derivatives(sim, x, u, step=step, tolerance=tolerance, max_dofs=max_dofs, terms=terms)


def render(result, path, *, title="", width=1200, height=700):
    """Draws a result (or a Simulator / Scene at rest) with the library's Cairo renderer to
    ``path`` (.png or .svg): the mesh colored by energy density, handles, cables, cavities,
    features and targets — the CLI's --png picture."""
    sim, x, u = _resolve(result)
    sim._render(x, u, str(path), title, int(width), int(height))
    return str(path)


def plot(result, ax=None, **kwargs):
    """Draws a result (or a Simulator / Scene at rest) with matplotlib; returns the Axes.
    See softmanip.plotting.plot for the options."""
    from .plotting import plot as _plot

    return _plot(result, ax=ax, **kwargs)
