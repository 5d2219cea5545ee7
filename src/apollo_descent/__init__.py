"""apollo-descent: the Apollo lunar-descent guidance of R-695 (Klumpp, 1971), flown closed-loop.

Kept light on purpose: heavy modules (numba kernels, pandas, matplotlib) load on first use.
The user-facing names live in :mod:`apollo_descent.api`.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
