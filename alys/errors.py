"""The two kinds of failure a user can meet, at the bottom layer so every side raises them.

``InputError``
    The input is not valid: a parameter outside its allowed range, a malformed spec,
    an unreadable file. The message names the parameter (or FILE:LINE) and the range.
    It subclasses ``ValueError``, so ``except ValueError`` keeps working.
``SolverError``
    Valid input on which a solver could not meet its promise; ``diagnostics`` holds
    what it knew when it gave up.

Anything else escaping the package is a bug of ours.
"""
from __future__ import annotations

__all__ = ["InputError", "SolverError"]


class InputError(ValueError):
    """Invalid user input; the message names the parameter and its allowed range."""


class SolverError(RuntimeError):
    """A solver did not converge. ``diagnostics`` holds what it knew when it gave up."""

    def __init__(self, message, **diagnostics):
        details = ", ".join(f"{k}={v!r}" for k, v in diagnostics.items())
        super().__init__(f"{message} ({details})" if details else message)
        self.diagnostics = diagnostics
