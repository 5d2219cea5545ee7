"""Studies of what R-695 derives but Apollo never flew (plain Python around :func:`apollo_descent.api`).

:mod:`.redesignation`  propellant penalty and deviation decay after P64 landing-site
                       redesignations, for the explicit (flown), implicit and alternate-T guidance.
:mod:`.gains`          the implicit guidance-parameter plane (zeta, P/T): propellant and accuracy.
:mod:`.optimal`        the fuel-optimal descent, the reference against which a flown descent is judged.
:mod:`.pitch`          the terminal-pitch study of the braking phase (targeting each pitch).

The commands (``apollo-descent study``, ``optimal``, ``target --sweep-pitch``) are in :mod:`apollo_descent.cli`.

Heavy imports (numba, pandas, matplotlib) happen inside the functions that need them.
"""
