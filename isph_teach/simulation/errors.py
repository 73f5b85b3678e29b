"""Exceptions a run raises, with messages that say what went wrong and what to try."""


class SimulationError(RuntimeError):
    """A run stopped because its state can no longer be trusted."""

    def __init__(self, message, step=None, t=None):
        where = f" at step {step} (t = {t:.6g} s)" if step is not None else ""
        super().__init__(f"{message}{where}")
        self.step, self.t = step, t


class PressureSolveFailed(SimulationError):
    """The pressure system did not converge too many times."""
