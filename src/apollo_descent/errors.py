"""Exceptions of the user-facing API."""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input: a scenario, override or targets file the package cannot accept.

    The message is one line naming the field, the bad value and what is allowed, e.g.
    ``vehicle.mass: '15 t' is not a mass; allowed units: kg, lb, lbm``. The CLI prints it on
    one line (``apollo-descent: error: ...``) and exits with status 2, without a traceback.
    A subclass of ``ValueError`` so that callers may catch either.
    """
