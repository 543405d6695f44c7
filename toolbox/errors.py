"""Errors a user can act on; the command line turns them into one line and exit code 2, and
its warnings into one line on stderr."""

__all__ = ["ConvergenceError", "GuidewalkError", "GuidewalkWarning"]


class GuidewalkError(Exception):
    """Base of guidewalk's own failures that are not bugs (the input or the model is at fault)."""


class ConvergenceError(GuidewalkError):
    """A numerical search (fixed point, gain tuning) did not converge."""


class GuidewalkWarning(UserWarning):
    """Base of guidewalk's warnings: something the user should know that does not stop the work."""
