"""campaign/gpu.py: the CUDA campaign kernel on numba's CUDA simulator, the one-line error where no GPU
is, and the PTX compile (no GPU needed) of the whole campaign kernel, flight included, and of its noise
and radar parts on their own.

The simulator runs a kernel as Python threads and calls the CPU-compiled flight from them: it tests
the kernel's thread indexing, the packing of the runs and the rows, not that the flight compiles for
a GPU; the PTX tests do that."""

from __future__ import annotations

import ctypes.util
import importlib.util
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from apollo_descent.jit import NOJIT

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _run(code: str, **env) -> subprocess.CompletedProcess:
    e = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), **env}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=e,
                          timeout=1800)


def _gpu_here() -> bool:
    from apollo_descent.campaign import gpu

    return gpu.unavailable_reason() is None


# ---------------------------------------------------------------------------------------------
# the simulator: rows equal to the CPU batch's
# ---------------------------------------------------------------------------------------------
SIM_COMPARE = """
    import math, sys
    from apollo_descent.campaign import batch, gpu
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CAMPAIGN_HISTORY_INTERVAL
    from apollo_descent.sim.scenario import read_scenario_file

    assert gpu.simulator() and gpu.unavailable_reason() is None
    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11")
    ids = [3, 0, 7, 2, 5]
    cpu = batch.fly_batch(raw, src, spec.raw, 21, ids, CAMPAIGN_HISTORY_INTERVAL)
    dev = gpu.fly_batch(raw, src, spec.raw, 21, ids, CAMPAIGN_HISTORY_INTERVAL)
    assert cpu.column_names == dev.column_names, (cpu.column_names, dev.column_names)
    bad = []
    for name in cpu.column_names:
        for x, y in zip(cpu.column(name).to_pylist(), dev.column(name).to_pylist(), strict=True):
            both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
            if not (x == y or both_nan):
                bad.append((name, x, y))
    print("ROWS", cpu.num_rows, "OUTCOMES", sorted(set(cpu.column("outcome").to_pylist())))
    print("DIFF", bad[:5])
    sys.exit(1 if bad or cpu.num_rows != len(ids) else 0)
"""


@pytest.mark.slow
@pytest.mark.skipif(NOJIT, reason="the simulated kernel calls the compiled flight")
def test_simulated_kernel_gives_the_cpu_batch_rows():
    p = _run(SIM_COMPARE, NUMBA_ENABLE_CUDASIM="1")
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-4000:]
    assert "ROWS 5" in p.stdout and "landed" in p.stdout and "DIFF []" in p.stdout


def test_fresh_memory_rows_are_new_io_and_new_state():
    from apollo_descent.campaign import gpu
    from apollo_descent.lgc.interface import new_io
    from apollo_descent.lgc.memory import new_state

    io, st = gpu.fresh_memory(3)
    for stacked, fresh in ((io, new_io()), (st, new_state())):
        assert len(stacked) == len(fresh)
        for a, b in zip(stacked, fresh, strict=True):
            assert a.shape == (3, *b.shape) and a.flags.c_contiguous and a.flags.writeable
            for r in range(3):
                np.testing.assert_array_equal(a[r], b)
    io[0][1, 0] = 5.0  # rows are separate memory
    assert io[0][0, 0] == 0.0 and io[0][2, 0] == 0.0


# ---------------------------------------------------------------------------------------------
# no GPU: a one-line error, exit 2
# ---------------------------------------------------------------------------------------------
@pytest.mark.skipif(_gpu_here(), reason="a CUDA GPU is here")
def test_montecarlo_gpu_without_a_gpu_is_a_one_line_error(tmp_path):
    out = tmp_path / "mc"
    p = subprocess.run([sys.executable, "-m", "apollo_descent.cli", "montecarlo", "--runs", "3", "--out", str(out),
                        "--gpu"], capture_output=True, text=True, timeout=600,
                       env={**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")})
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "--gpu" in lines[0] and "no CUDA GPU" in lines[0], p.stderr
    assert "Traceback" not in p.stderr and not out.exists()  # nothing written


@pytest.mark.skipif(_gpu_here(), reason="a CUDA GPU is here")
def test_api_refuses_gpu_with_workers_or_scheduler_and_without_a_gpu(tmp_path):
    from apollo_descent import api
    from apollo_descent.errors import InputError

    with pytest.raises(InputError, match="--gpu: not with --workers 2"):
        api.monte_carlo(tmp_path / "a", runs=2, workers=2, gpu=True)
    with pytest.raises(InputError, match="--gpu: not with --scheduler"):
        api.monte_carlo(tmp_path / "b", runs=2, scheduler="tcp://127.0.0.1:1", gpu=True)
    with pytest.raises(InputError, match="no CUDA GPU"):
        api.monte_carlo(tmp_path / "c", runs=2, gpu=True)
    assert not any(tmp_path.iterdir())


# ---------------------------------------------------------------------------------------------
# PTX without a GPU (numba-cuda with the CUDA toolkit's NVVM and NVRTC: the [gpu] extra)
# ---------------------------------------------------------------------------------------------
def _ptx_toolchain() -> bool:
    if importlib.util.find_spec("numba_cuda") is None:
        return False
    try:
        from cuda.pathfinder import load_nvidia_dynamic_lib

        load_nvidia_dynamic_lib("nvvm")
        load_nvidia_dynamic_lib("nvrtc")
        return True
    except Exception:  # noqa: BLE001 - any failure to find them: no toolchain
        return bool(ctypes.util.find_library("nvvm") and ctypes.util.find_library("nvrtc"))


needs_ptx = pytest.mark.skipif(NOJIT or not _ptx_toolchain(),
                               reason="numba-cuda with NVVM/NVRTC not installed (pip install '.[gpu]')")

PTX_PARTS = """
    import sys
    from numba import cuda
    from apollo_descent.campaign.gpu import compile_ptx
    from apollo_descent.sim.loop import RadarParams
    from apollo_descent.world import radar as RD
    from apollo_descent.world import rng as G

    def noise(RNGS, SEEDS, OUT):
        i = cuda.grid(1)
        if i < OUT.shape[0]:
            G.rng_seed(RNGS[i], SEEDS[i])
            OUT[i, 0] = G.rng_normal(RNGS[i])
            OUT[i, 1] = G.rng_random(RNGS[i])

    def radar(RNGS, V, R, CB, M, B, S, NORB, XS, HS, RA, ANTS, MS, OUT):
        i = cuda.grid(1)
        if i < OUT.shape[0]:
            RDR = RadarParams(RA[0], RA[1], RA[2], RA[3], RA[4], RA[5], RA[6], RA[7], RA[8], RA[9], RA[10], RA[11],
                              RA[12], RA[13], RA[14], RA[15], RA[16], RA[17], RA[18], RA[19], RA[20])
            RD.antenna_command_position2(ANTS[i], RDR)
            RD.antenna_drive(ANTS[i], MS[i], RDR, 0.05, 1.0)
            c, ok = RD.sample_velocity_rng(V[i], CB, M, B, 3000.0, True, RDR, RNGS[i])
            cnt, low, inwin, s = RD.sample_altimeter_rng(R[i], CB, M, B, S, NORB, XS, HS, 1737400.0, ok, RDR,
                                                         RNGS[i])
            OUT[i, 0], OUT[i, 1], OUT[i, 2] = c
            OUT[i, 3] = cnt
            OUT[i, 4] = s if inwin else -s

    m2, m1 = "float64[:,:]", "float64[:]"
    for name, fn, sig in (("noise", noise, f"void({m2}, int64[:], {m2})"),
                          ("radar", radar, f"void({m2}, {m2}, {m2}, {m2}, {m2}, {m2}, {m1}, {m1}, {m1}, {m1}, {m1}, "
                                          f"{m2}, float64[:,:,:], {m2})")):
        ptx = compile_ptx(fn, sig, cc=(9, 0))
        assert ".target sm_90" in ptx and ".entry" in ptx, ptx[:400]
        # no call into numba's CPU runtime (an allocation or np.random would need it)
        assert "NRT_" not in ptx and "numba_rnd" not in ptx
        print(name, "PTX", len(ptx))
"""


@pytest.mark.slow
@needs_ptx
def test_noise_and_radar_measurement_compile_to_ptx_without_a_gpu():
    p = _run(PTX_PARTS)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-4000:]
    assert "noise PTX" in p.stdout and "radar PTX" in p.stdout


PTX_FLIGHT = """
    import time
    from apollo_descent.campaign import batch, gpu
    from apollo_descent.campaign.dispersions import load_spec
    from apollo_descent.campaign.runner import CAMPAIGN_HISTORY_INTERVAL
    from apollo_descent.sim.scenario import read_scenario_file

    raw, src = read_scenario_file("apollo11")
    spec = load_spec("apollo11")
    stacks = []

    def keep(stack):  # the batch's stack, flown on the CPU
        stacks.append(stack)
        return stack.fly()

    batch.fly_batch(raw, src, spec.raw, 21, [0, 1], CAMPAIGN_HISTORY_INTERVAL, fly_stack=keep)
    t = time.perf_counter()
    ptx = gpu.campaign_ptx(stacks[0], cc=(9, 0))
    took = time.perf_counter() - t
    assert ".target sm_90" in ptx and ".entry" in ptx, ptx[:400]
    assert "fly_kernel" in ptx and "truth_substep" in ptx and "guidance_pass" in ptx  # the flight is in it
    # no call into numba's CPU runtime (an allocation or np.random would need it), nothing left to link
    assert "NRT_" not in ptx and "numba_rnd" not in ptx and ".extern" not in ptx
    print("flight PTX", len(ptx), f"{took:.1f} s")
    # and ptxas (nvJitLink's) makes sm_90 machine code of it
    t = time.perf_counter()
    size, report = gpu.assemble_ptx(ptx, cc=(9, 0))
    assert size > 100_000 and "registers" in report, (size, report)
    print("cubin", size, f"{time.perf_counter() - t:.1f} s:", report)
"""


def _jitlink() -> bool:
    try:
        from cuda.bindings import nvjitlink  # noqa: F401
        from cuda.pathfinder import load_nvidia_dynamic_lib

        load_nvidia_dynamic_lib("nvJitLink")
        return True
    except Exception:  # noqa: BLE001 - any failure to find it: no linker
        return False


@pytest.mark.slow
@needs_ptx
@pytest.mark.skipif(NOJIT or not _jitlink(), reason="nvJitLink not installed (pip install '.[gpu]')")
def test_the_campaign_kernel_with_the_whole_flight_compiles_to_ptx_and_machine_code_without_a_gpu():
    p = _run(PTX_FLIGHT)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-4000:]
    assert "flight PTX" in p.stdout and "cubin" in p.stdout


# ---------------------------------------------------------------------------------------------
# what ptxas's report says: registers and residency (no toolchain needed)
# ---------------------------------------------------------------------------------------------
def test_parse_resources_reads_ptxas_report():
    from apollo_descent.campaign.gpu import parse_resources

    report = ("used 255 registers, used 5 barriers, 888 stack, 0 bytes smem, 6264 bytes cmem[0], 0 bytes lmem; "
              "848 bytes stack frame, 1320 bytes spill stores, 2172 bytes spill loads")
    assert parse_resources(report) == {"registers": 255, "stack_bytes": 848, "spill_store_bytes": 1320,
                                       "spill_load_bytes": 2172}
    assert parse_resources("used 40 registers")["stack_bytes"] == 0


def test_residency_follows_the_register_file():
    """The CUDA occupancy rules for compute capability 8.x/9.x: 65 536 registers an SM, given out per
    warp in units of 256; at most 2048 threads and 32 blocks an SM."""
    from apollo_descent.campaign.gpu import residency

    assert residency(255, 64) == 256    # 256 registers a thread: 8 warps
    assert residency(128, 64) == 512    # 16 warps
    assert residency(40, 64) == 1600    # 1280 registers a warp: 51 warps, 25 whole 2-warp blocks
    assert residency(32, 256) == 2048   # the thread limit
    assert residency(16, 32) == 1024    # the 32-block limit
    assert residency(255, 512) == 0     # a block needs more registers than an SM has
    with pytest.raises(ValueError, match="registers 0"):
        residency(0, 64)
