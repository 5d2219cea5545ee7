"""Dispersed descents per second on a CUDA GPU (campaign/gpu.py; issue 20's goal: 10^6 descents in at
most 60 s), against the compiled CPU batch of the same runs in the same run of this script.

    python benchmarks/gpu.py [RUNS] [--cpu-runs N] [--static]

RUNS (default 100 000) dispersed apollo11 runs are drawn and packed once (campaign/batch.py
prepare_batch and Stack, timed apart), then flown in one kernel
launch (the first launch of a session compiles the kernel: a warm-up launch of 64 runs comes first).
Printed: the packing rate, the kernel's descents/s (wall time of launch + copies), the CPU batch's
descents/s on one core for the first --cpu-runs runs (default 200), and how close the GPU's campaign
rows come to the CPU batch's for those runs (the same outcomes; the largest relative difference of
the numbers: NVVM's fused multiply-adds and libdevice's functions round differently from the CPU).

Without a GPU nothing is measured. Where the [gpu] extra's compilers are installed, it then shows
what can be known without one (also with ``--static`` on a GPU): the campaign kernel, the whole
flight included, compiled to PTX for sm_90 and assembled to machine code (campaign/gpu.py
campaign_ptx, assemble_ptx), with the seconds each took, the registers, stack and spills of a
thread and how many runs an H100's 132 SMs hold at once at those registers.
"""

from __future__ import annotations

import math
import sys
import time


def _rows_compared(a, b) -> str:
    """How close two campaign tables are: bit-equal, or the runs whose outcomes differ and the largest
    relative difference of the numeric columns (with the column)."""
    if a.column_names != b.column_names:
        return f"different columns: {a.column_names} / {b.column_names}"
    worst, where, equal = 0.0, "", True
    for name in a.column_names:
        for x, y in zip(a.column(name).to_pylist(), b.column(name).to_pylist(), strict=True):
            both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
            if x == y or both_nan:
                continue
            equal = False
            if isinstance(x, (int, float)) and isinstance(y, (int, float)) and math.isfinite(x) and math.isfinite(y):
                rel = abs(x - y) / max(1.0, abs(x), abs(y))
                if rel > worst:
                    worst, where = rel, name
    if equal:
        return "bit for bit equal"
    outcomes = sum(x != y for x, y in zip(a.column("outcome").to_pylist(), b.column("outcome").to_pylist(),
                                          strict=True))
    return (f"{outcomes} of {a.num_rows} runs with another outcome; largest relative difference "
            f"{worst:.2e} ({where})")


def static(sms: int = 132) -> None:
    """The campaign kernel compiled and assembled for sm_90 without a GPU, and what that says for a GPU of
    ``sms`` streaming multiprocessors (an H100 SXM: 132)."""
    from apollo_descent.campaign import batch, gpu
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CAMPAIGN_HISTORY_INTERVAL
    from apollo_descent.sim.scenario import read_scenario_file

    try:
        import numba_cuda  # noqa: F401
        from cuda.bindings import nvjitlink  # noqa: F401
    except ImportError:
        print("benchmarks/gpu.py: the [gpu] extra is not installed (pip install 'apollo-descent[gpu]'): "
              "no PTX either")
        return
    raw, src = read_scenario_file("apollo11")
    stacks = []

    def keep(stack):
        stacks.append(stack)
        return stack.fly()

    batch.fly_batch(raw, src, load_spec("apollo11").raw, 0, [0, 1], CAMPAIGN_HISTORY_INTERVAL, fly_stack=keep)
    t = time.perf_counter()
    ptx = gpu.campaign_ptx(stacks[0], cc=(9, 0))
    t_ptx = time.perf_counter() - t
    t = time.perf_counter()
    size, report = gpu.assemble_ptx(ptx, cc=(9, 0))
    t_sass = time.perf_counter() - t
    res = gpu.parse_resources(report)
    per_sm = gpu.residency(res["registers"])
    print(f"campaign kernel (the whole flight) to PTX for sm_90: {len(ptx)} characters in {t_ptx:.1f} s; "
          f"runtime calls in it: {'none' if 'NRT_' not in ptx and '.extern' not in ptx else 'SOME'}")
    print(f"assembled by ptxas (nvJitLink): a {size}-byte cubin in {t_sass:.1f} s: {report}")
    print(f"a thread: {res['registers']} registers, {res['stack_bytes']}-byte stack frame, "
          f"{res['spill_store_bytes']} bytes of spill stores; an SM holds {per_sm} runs at a time "
          f"({gpu.THREADS_PER_BLOCK}-thread blocks), an H100's {sms} SMs {per_sm * sms}")
    print("no rate: that needs a GPU")


def main(argv: list[str]) -> int:
    import numpy as np

    from apollo_descent.campaign import batch, gpu
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CAMPAIGN_HISTORY_INTERVAL
    from apollo_descent.sim import outputs as O  # noqa: N812
    from apollo_descent.sim.scenario import read_scenario_file

    args = [a for a in argv if not a.startswith("--")]
    runs = int(args[0]) if args else 100_000
    cpu_runs = int(argv[argv.index("--cpu-runs") + 1]) if "--cpu-runs" in argv else 200
    reason = gpu.unavailable_reason()
    if reason is not None:
        print(f"benchmarks/gpu.py: nothing measured: {reason}")
        static()
        return 0
    if "--static" in argv:
        static()
    if gpu.simulator():
        print("benchmarks/gpu.py: numba's CUDA simulator is on (NUMBA_ENABLE_CUDASIM): its rate means nothing")
    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11")
    hi = CAMPAIGN_HISTORY_INTERVAL
    # warm-up: compiles the kernel, loads the CPU batch kernel
    _, _, warm = batch.prepare_batch(raw, src, spec.raw, 0, range(64), hi)
    gpu.fly_stack(batch.Stack([x for x in warm if not isinstance(x, str)]))
    batch.fly_batch(raw, src, spec.raw, 0, range(1), hi)
    t = time.perf_counter()
    _, _, prepared = batch.prepare_batch(raw, src, spec.raw, 0, range(runs), hi)
    stack = batch.Stack([x for x in prepared if not isinstance(x, str)])
    t_pack = time.perf_counter() - t
    t = time.perf_counter()
    _, _, _, INFO, _ = gpu.fly_stack(stack)
    t_fly = time.perf_counter() - t
    written = int(np.isfinite(INFO[:, O.I_OUTCOME]).sum())  # runs whose outcome the kernel wrote
    print(f"device: {gpu.device_name()}")
    print(f"{stack.n} runs packed in {t_pack:.1f} s ({stack.n / t_pack:.0f} runs/s)")
    print(f"GPU kernel: {stack.n} descents in {t_fly:.2f} s: {stack.n / t_fly:.0f} descents/s "
          f"({written} outcomes written); 10^6 would take {1e6 / (stack.n / t_fly):.0f} s of flying")
    ids = range(min(cpu_runs, runs))
    t = time.perf_counter()
    cpu = batch.fly_batch(raw, src, spec.raw, 0, ids, hi)
    t_cpu = time.perf_counter() - t
    dev = gpu.fly_batch(raw, src, spec.raw, 0, ids, hi)
    print(f"CPU batch (one core, drawing and packing included): {len(ids) / t_cpu:.0f} descents/s")
    print(f"GPU rows against the CPU batch's for runs 0..{len(ids) - 1}: {_rows_compared(cpu, dev)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
