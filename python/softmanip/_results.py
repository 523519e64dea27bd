"""Result classes of the Python-level solvers (StaticsResult lives in the extension)."""

from dataclasses import dataclass, field
from typing import Any, List, Optional

import numpy as np


@dataclass(frozen=True)
class SimulationResult:
    """Frames of Simulator.simulate.

    times: (steps+1,) — frame k at t = k*h (frame 0 is the initial state).
    frames: (steps+1, N, 2) float64 — the positions of every frame (filled by the solver in place).
    controls: (steps, m) — the control of each step.
    velocities: (N, 2) — at the last frame.  iterations: (steps,) Newton iterations per step.
    positions: (N, 2) — the last frame (a view of ``frames``).
    """

    times: np.ndarray
    frames: np.ndarray
    controls: np.ndarray
    velocities: np.ndarray
    iterations: np.ndarray
    kinetic_energy: float
    timestep: float
    simulator: Any = field(repr=False)

    @property
    def positions(self):
        return self.frames[-1]

    @property
    def control(self):
        return self.controls[-1]

    def write(self, path):
        """Writes the run to ``path``, the format by its extension (softmanip.output_formats()):
        .pvd (a ParaView time series: ``NAME_0000.vtu``, ... beside it, one per frame), .json (the
        frames, as the CLI's ``simulate --output``), or the last frame alone (.vtu, .png, .svg,
        .pdf). Atomic: a failure leaves nothing. Raises OSError naming the path when it cannot be
        written, ValueError for an unsupported extension. Returns the path."""
        path = str(path)
        self.simulator._write_series(path, self.times, self.frames, self.controls, self.timestep)
        return path


@dataclass(frozen=True)
class IkResult:
    """Result of Simulator.ik.

    control (m,), positions (N, 2): the final controls and their equilibrium.
    objective: 1/2 sum |s_f - t_f|^2 at the end (no regularizer).  history: (iterations+1,) the
    objective O (regularizer included) after each iteration, iteration 0 the start.
    history_detail: per iteration a dict (objective, target_objective, step_norm, weight, damping,
    statics_solves, newton_iterations).  active_bounds: controls on a bound at the end, as dicts
    (control, name, bound 'lower'|'upper', value).  features, targets: (F, 2).
    """

    control: np.ndarray
    positions: np.ndarray
    objective: float
    max_feature_error: float
    converged: bool
    reachable: bool
    iterations: int
    history: np.ndarray
    history_detail: List[dict]
    active_bounds: List[dict]
    message: str
    method: str
    gradient: str
    regularizer: dict
    features: np.ndarray
    targets: np.ndarray
    rigid_fit: dict
    simulator: Any = field(repr=False)
    time_ms: float = field(default=0.0, repr=False)  #: wall time of the solve
    initial_statics: str = field(default="", repr=False)  #: how the first equilibrium was reached, if not in one solve
    settings: dict = field(default_factory=dict, repr=False)  #: the optimizer's other settings (recorded by write)

    def write(self, path):
        """Writes the result to ``path``, the format by its extension (softmanip.output_formats()):
        .json (the IK result record, the same as the CLI's ``ik --output result.json``), .vtu (the
        equilibrium at the solution) or a picture (.png, .svg, .pdf). Atomic: a failure leaves
        nothing. Raises OSError naming the path when it cannot be written, ValueError for an
        unsupported extension. Returns the path."""
        path = str(path)
        self.simulator._write_ik(path, self)
        return path


@dataclass(frozen=True)
class DerivativeCheck:
    """One row of softmanip.check_derivatives: a term (or 'total') at one state."""

    term: str
    gradient_abs_error: float
    gradient_rel_error: float
    hessian_abs_error: float
    hessian_rel_error: float
    control_checked: bool
    control_abs_error: Optional[float]
    control_rel_error: Optional[float]
    passed: bool
