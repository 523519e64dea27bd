"""softmanip.SolveError: a solve that did not succeed."""


class SolveError(RuntimeError):
    """A solve failed (statics did not converge, a dynamics step failed, an IK start failed).

    Attributes
    ----------
    positions : numpy.ndarray, shape (N, 2)
        The last good state: the configuration the failed solve started from (the previous
        equilibrium, or the last completed time step of a simulation).
    report : dict
        The Newton report of the failed solve (converged, iterations, gradient_norm, energy,
        force_scale, factorizations, last_shift, gradient_norms, message); empty when the failure
        was not a Newton solve.
    step : int or None
        For Simulator.simulate: the step that failed (1-based). ``frames`` then holds the frames
        0 .. step-1 and ``velocities`` the last good velocities.
    """

    def __init__(self, message, positions=None, report=None, step=None, frames=None, velocities=None):
        super().__init__(message)
        self.positions = positions
        self.report = report if report is not None else {}
        self.step = step
        self.frames = frames
        self.velocities = velocities

    def __reduce__(self):
        # With its attributes (an exception pickles as cls(*args) otherwise): it comes back from
        # a Dask worker whole.
        return (type(self), (str(self), self.positions, self.report, self.step, self.frames, self.velocities))
