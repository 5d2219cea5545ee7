"""The one compilation decorator of the package.

Every compiled routine is written once, in the numba-compatible subset of Python, and decorated
with :func:`kernel`. Setting the environment variable ``APOLLO_DESCENT_NOJIT=1`` before the
package is imported runs the very same functions as plain Python (for debugging and coverage).
"""

from __future__ import annotations

import os

NOJIT = os.environ.get("APOLLO_DESCENT_NOJIT", "").strip().lower() in ("1", "true", "yes", "on")


def kernel(fn=None, **options):
    """Compile ``fn`` with ``numba.njit(cache=True)``, or return it unchanged when NOJIT is set.

    Usable bare (``@kernel``) or with numba options (``@kernel(inline="always")``).
    """

    def wrap(f):
        if NOJIT:
            return f
        import numba

        opts = {"cache": True, "nogil": True, "error_model": "numpy"}
        opts.update(options)
        return numba.njit(**opts)(f)

    if fn is not None:
        return wrap(fn)
    return wrap
