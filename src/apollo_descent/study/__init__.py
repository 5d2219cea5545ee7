"""Studies of what R-695 derives but Apollo never flew (plain Python around :func:`apollo_descent.api`).

:mod:`.redesignation`  propellant penalty and deviation decay after P64 landing-site
                       redesignations, for the explicit (flown), implicit and alternate-T guidance.
:mod:`.gains`          the implicit guidance-parameter plane (zeta, P/T): propellant and accuracy.
:mod:`.commands`       ``apollo-descent study redesignation|gains`` (argument parsing and printing).

Heavy imports (numba, pandas, matplotlib) happen inside the functions that need them.
"""
