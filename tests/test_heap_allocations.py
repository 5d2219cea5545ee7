"""The compiled descent keeps off the heap (the speed rules of sim/loop.py and vec.py).

Not a timing test: numba's own allocation counter, which is deterministic. A dispersed apollo11
descent made about 94 000 heap allocations when the 3-vector helpers returned small arrays, and
makes about 6 000 now (most of them in the once-per-pass LR bookkeeping and the ignition
algorithm); 20 000 leaves room for honest changes but not for a helper that allocates on every
substep or DAP cycle (14 000 substeps, 7 000 DAP cycles per descent).
"""

from __future__ import annotations

import numpy as np
import pytest

from apollo_descent.jit import NOJIT

pytestmark = [pytest.mark.slow, pytest.mark.skipif(NOJIT, reason="counts numba's allocations")]


def _allocations(fn) -> tuple[int, int]:
    """numba heap allocations and frees while fn() runs."""
    from numba.core.runtime import _nrt_python, rtsys

    _nrt_python.memsys_enable_stats()
    try:
        before = rtsys.get_allocation_stats()
        fn()
        after = rtsys.get_allocation_stats()
        return after.alloc - before.alloc, after.free - before.free
    finally:
        _nrt_python.memsys_disable_stats()


def test_a_dispersed_descent_makes_few_heap_allocations():
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CAMPAIGN_HISTORY_INTERVAL, scenario_for_run
    from apollo_descent.sim.run import fly_scenario
    from apollo_descent.sim.scenario import read_scenario_file

    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11")
    sc, _, _ = scenario_for_run(raw, src, spec.raw, 0, 7, CAMPAIGN_HISTORY_INTERVAL)
    fly_scenario(sc)  # compile or load first
    result = {}
    n, freed = _allocations(lambda: result.setdefault("r", fly_scenario(sc)))
    r = result["r"]
    assert r.outcome == "landed"
    assert np.isfinite(r.touchdown["vertical_velocity_mps"])
    # the flight itself: ~14 000 substeps and ~7 000 DAP cycles
    assert r.info["flight_time_s"] > 600.0
    assert 0 < n < 20_000, f"{n} heap allocations in one descent"
    # every one is freed: a kernel compiled without reference counting (jit.kernel refcount=False)
    # that received a new array from a callee would leak it
    assert freed == n, f"{n - freed} of {n} heap allocations of one descent never freed"


def test_the_flight_itself_allocates_nothing():
    """``sim.loop.fly_kernel`` (what a CUDA thread flies too, campaign/gpu.py) makes no heap allocation:
    its count is that of a compiled function that only receives the same arguments (numba wraps each
    array argument in a counted meminfo as it enters compiled code)."""
    import numba

    from apollo_descent.campaign.batch import ALARM_ROWS, EVENT_ROWS
    from apollo_descent.lgc.interface import new_io
    from apollo_descent.lgc.memory import new_state
    from apollo_descent.sim import loop as L  # noqa: N812
    from apollo_descent.sim import outputs as O  # noqa: N812
    from apollo_descent.sim.run import flight_inputs
    from apollo_descent.sim.scenario import load_scenario

    (K, P, RDR, PAD, FL, CREW, TERR), nh_max = flight_inputs(load_scenario("apollo11"))

    def args():
        rec = L.Recording(np.empty((nh_max, O.H_NCOL)), np.full((EVENT_ROWS, O.EV_NCOL), np.nan),
                          np.full((ALARM_ROWS, 2), np.nan), np.full(O.I_N, np.nan), np.full((0, O.G_NCOL), np.nan))
        return K, P, RDR, PAD, FL, CREW, TERR, rec, new_io(), new_state(), L.new_work(CREW)

    @numba.njit
    def receive(K, P, RDR, PAD, FL, CREW, TERR, REC, io, st, wk):
        return REC.INFO.shape[0]

    receive(*args())
    L.fly_kernel(*args())  # compile or load first
    a, b = args(), args()
    n_receive, _ = _allocations(lambda: receive(*a))
    out = {}
    n_fly, freed = _allocations(lambda: out.setdefault("counts", L.fly_kernel(*b)))
    assert out["counts"][0] > 100  # history rows: a whole descent was flown
    assert n_receive > 0 and n_fly == n_receive and freed == n_fly, (n_fly, n_receive, freed)
