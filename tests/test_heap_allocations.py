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
