"""Campaign runs on a CUDA GPU: one thread per dispersed run, each flying the closed loop itself.

No hand copy of the flight software: the kernel below calls the loop's own ``sim.loop.fly_kernel``,
which numba's CUDA target compiles as a device function from the same Python source (``@kernel``
functions called from a CUDA kernel are compiled for the device). The runs are drawn, packed and tabulated by the CPU
batch's own :func:`apollo_descent.campaign.batch.fly_batch` (its ``fly_stack`` hook hands each
:class:`~apollo_descent.campaign.batch.Stack` to :func:`fly_stack` here). What differs is only where
each run's arrays live: every per-run input, every output, the flight computer's fresh memory
(``lgc`` ComputerIO and LGCState) and the flight's own arrays (``sim.loop.Work``: the world, the
scheduler's scalars, the crew script's flags, the radar beams, the noise generator's state) are rows
of device arrays with a run axis, so that a thread allocates nothing.

State of the port (docs/campaigns.md, "A GPU kernel"): the whole kernel, flight included, compiles
to PTX with no call into numba's CPU runtime (:func:`campaign_ptx`, without a GPU), and ptxas makes
sm_90 machine code of it (:func:`assemble_ptx`: 255 registers a thread, an 888-byte stack). No GPU has been
available to this work, so it has never been launched on one: no GPU rate has been measured, and
whether a GPU's rows equal the CPU's bit for bit is unknown (NVVM contracts multiply-adds into FMAs
and libdevice's sin, cos, atan2... are not glibc's). Under numba's CUDA simulator
(``NUMBA_ENABLE_CUDASIM=1``) the kernel runs as Python threads and calls the CPU-compiled flight:
that tests the kernel's indexing, packing and rows.

``pip install 'apollo-descent[gpu]'`` brings numba-cuda (the maintained CUDA target of numba) and the
CUDA toolkit's compiler libraries from PyPI.
"""

from __future__ import annotations

import numpy as np
from numba import cuda

from ..errors import InputError
from ..lgc.interface import ComputerIO, new_io
from ..lgc.memory import LGCState, new_state
from ..sim import loop as L  # noqa: N812
from .batch import N_PLANT, N_RADAR, Stack
from .batch import fly_batch as batch_fly

THREADS_PER_BLOCK = 64
N_IO = len(ComputerIO._fields)
N_ST = len(LGCState._fields)


class GpuError(InputError):
    """No CUDA GPU to fly on, or the kernel failed to compile or to run on it (a one-line message)."""


def simulator() -> bool:
    """True when numba runs CUDA kernels in its simulator (NUMBA_ENABLE_CUDASIM=1 before numba is imported)."""
    return _is_simulator()


def unavailable_reason() -> str | None:
    """Why no campaign can be flown on a GPU here (None: a CUDA GPU, or the simulator, is there)."""
    try:
        if cuda.is_available():
            return None
    except Exception as e:  # noqa: BLE001 - a broken driver is 'no GPU' too
        return f"--gpu: no usable CUDA GPU here ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})"
    return ("--gpu: no CUDA GPU here (numba.cuda finds no driver or device); run the campaign without --gpu, "
            "on the CPU cores")


def device_name() -> str:
    """The GPU's name and compute capability (or the simulator's)."""
    if simulator():
        return "numba CUDA simulator"
    dev = cuda.get_current_device()
    name = dev.name.decode() if isinstance(dev.name, bytes) else str(dev.name)
    return f"{name} (compute capability {dev.compute_capability[0]}.{dev.compute_capability[1]})"


def require_gpu() -> None:
    """Raise the one-line GpuError of :func:`unavailable_reason` when there is no GPU."""
    reason = unavailable_reason()
    if reason is not None:
        raise GpuError(reason)


# ---------------------------------------------------------------------------------------------
# the kernel: one thread per run
# ---------------------------------------------------------------------------------------------
def _is_simulator() -> bool:
    from numba import config

    return bool(getattr(config, "ENABLE_CUDASIM", 0))


if _is_simulator():
    # the simulator hands a kernel wrappers of its NumPy arrays; the flight is CPU code there
    def host(a):
        inner = vars(a).get("_item", a) if hasattr(a, "__dict__") else a  # FakeWithinKernelCUDAArray
        return getattr(inner, "_ary", inner)

    def fixed(a, n):
        return tuple(a[:n])
else:
    try:  # numba-cuda's own copy of the intrinsic (numba's CPU one is not typed by the CUDA target)
        from numba.cuda.np.unsafe.ndarray import to_fixed_tuple as fixed
    except ImportError:  # numba's built-in (deprecated) CUDA target
        from numba.np.unsafe.ndarray import to_fixed_tuple as fixed

    @cuda.jit(device=True, inline="always")
    def host(a):
        return a


def campaign_kernel(K, PARR, RARR, TGB, TGA, IGN, ABSC, SLOPE, TLAND, S, R0, V0, DR0, DV0, IMU, DROP, REDES, RODC,
                    TAKEOVER, LRCMD, XS, HS, NH, HIST, EV, AL, INFO, GL, COUNTS, IO, ST, WK):
    """Thread r flies run r of the stack (the arguments of :func:`kernel_args`) through ``fly_kernel``."""
    r = cuda.grid(1)
    if r >= PARR.shape[0]:
        return
    P = L.PlantParams(*fixed(host(PARR)[r], N_PLANT))
    RDR = L.RadarParams(*fixed(host(RARR)[r], N_RADAR))
    PAD = L.PadLoad(host(TGB)[r], host(TGA)[r], host(IGN)[r], host(ABSC), host(SLOPE))
    FL = L.Start(host(TLAND)[r], host(S)[r], host(R0)[r], host(V0)[r], host(DR0)[r], host(DV0)[r], host(IMU)[r],
                 host(DROP))
    CREW = L.Crew(host(REDES), host(RODC), host(TAKEOVER), host(LRCMD))
    TERR = L.Terrain(host(XS), host(HS))
    REC = L.Recording(host(HIST)[r, :host(NH)[r]], host(EV)[r], host(AL)[r], host(INFO)[r], host(GL)[r])
    io = ComputerIO(host(IO[0])[r], host(IO[1])[r], host(IO[2])[r], host(IO[3])[r], host(IO[4])[r],
                    host(IO[5])[r], host(IO[6])[r], host(IO[7])[r], host(IO[8])[r], host(IO[9])[r])
    st = LGCState(host(ST[0])[r], host(ST[1])[r], host(ST[2])[r], host(ST[3])[r], host(ST[4])[r],
                  host(ST[5])[r], host(ST[6])[r])
    TR = L.Truth(host(WK[0])[r], host(WK[1])[r], host(WK[2])[r], host(WK[3])[r], host(WK[4])[r], host(WK[5])[r],
                 host(WK[6])[r], host(WK[7])[r], host(WK[8])[r], host(WK[9])[r], host(WK[10])[r], host(WK[11])[r],
                 host(WK[12])[r], host(WK[13])[r], host(WK[14])[r])
    wk = L.Work(TR, host(WK[15])[r], host(WK[16])[r], host(WK[17])[r], host(WK[18])[r], host(WK[19])[r])
    nh, nev, nal, ngl = L.fly_kernel(K, P, RDR, PAD, FL, CREW, TERR, REC, io, st, wk)
    C = host(COUNTS)
    C[r, 0] = nh
    C[r, 1] = nev
    C[r, 2] = nal
    C[r, 3] = ngl


N_WK = len(L.Truth._fields) + len(L.Work._fields) - 1
assert N_IO == 10 and N_ST == 7 and N_WK == 20, "campaign_kernel spells out ComputerIO's, LGCState's and Work's fields"
_KERNEL = {}


def _kernel():
    """The compiled campaign kernel (compiled on first launch)."""
    if "k" not in _KERNEL:
        _KERNEL["k"] = cuda.jit(campaign_kernel)
    return _KERNEL["k"]


def fresh_memory(n: int) -> tuple:
    """The flight computer's fresh boundary and memory for n runs: (IO, ST), tuples of arrays with a
    run axis, every row the arrays of :func:`lgc.interface.new_io` and :func:`lgc.memory.new_state`."""
    def stacked(parts):
        return tuple(np.ascontiguousarray(np.broadcast_to(a, (n, *a.shape))) for a in parts)

    return stacked(new_io()), stacked(new_state())


def fresh_work(n: int, crew) -> tuple:
    """The flight's own arrays for n runs of the crew script ``crew`` (sim.loop.Crew): a tuple of arrays
    with a run axis, every row an array of :func:`sim.loop.new_work` (the Truth's fields, then the
    other fields of Work)."""
    wk = L.new_work(crew)
    return tuple(np.ascontiguousarray(np.broadcast_to(a, (n, *a.shape))) for a in (*wk.TR, *wk[1:]))


def kernel_args(stack: Stack) -> tuple:
    """The kernel's arguments for a stack (host arrays), outputs NaN as :meth:`Stack.fly` makes them."""
    HIST, EV, AL, INFO, GL, COUNTS = stack.outputs()
    TLAND, S, R0, V0, DR0, DV0, IMU, DROP = stack.START
    IO, ST = fresh_memory(stack.n)
    WK = fresh_work(stack.n, stack.CREW)
    return (stack.K, stack.PARR, stack.RARR, stack.TGB, stack.TGA, stack.IGN, stack.ABSC, stack.SLOPE, TLAND, S, R0,
            V0, DR0, DV0, IMU, DROP, *stack.CREW, *stack.TERR, stack.NH, HIST, EV, AL, INFO, GL, COUNTS, IO, ST, WK)


def fly_stack(stack: Stack):
    """Fly a stack on the GPU, one thread per run; returns (HIST, EV, AL, INFO, COUNTS) as
    :meth:`apollo_descent.campaign.batch.Stack.fly` does."""
    require_gpu()
    args = kernel_args(stack)
    HIST, EV, AL, INFO, GL, COUNTS = args[23:29]
    dev = [cuda.to_device(a) if isinstance(a, np.ndarray) else a for a in args[:29]]
    for group in args[29:]:  # IO, ST, WK
        dev.append(tuple(cuda.to_device(a) for a in group))
    blocks = (stack.n + THREADS_PER_BLOCK - 1) // THREADS_PER_BLOCK
    try:
        _kernel()[blocks, THREADS_PER_BLOCK](*dev)
        cuda.synchronize()
    except GpuError:
        raise
    except Exception as e:  # noqa: BLE001 - numba's typing/lowering errors are many pages long
        if simulator():
            raise
        first = next((ln.strip() for ln in str(e).splitlines() if ln.strip()), type(e).__name__)
        raise GpuError(f"--gpu: the CUDA kernel failed on this GPU ({type(e).__name__}: {first}); "
                       "see docs/campaigns.md 'A GPU kernel'") from None
    out = [dev[23 + i].copy_to_host() for i in range(6)]
    HIST, EV, AL, INFO, _, COUNTS = out
    return HIST, EV, AL, INFO, COUNTS


def fly_batch(scenario_raw, scenario_source, spec_raw, seed, run_ids, history_interval):
    """:func:`apollo_descent.campaign.batch.fly_batch` with its stacks flown on the GPU (:func:`fly_stack`):
    the same draws, packing and rows."""
    return batch_fly(scenario_raw, scenario_source, spec_raw, seed, run_ids, history_interval, fly_stack=fly_stack)


def run_batch(job):
    """The campaign engine "gpu" (campaign/runner.py ENGINES): a batch job flown on the GPU."""
    from .runner import CAMPAIGN_HISTORY_INTERVAL

    scenario_raw, scenario_source, spec_raw, seed, run_ids = job
    return fly_batch(scenario_raw, scenario_source, spec_raw, seed, run_ids, CAMPAIGN_HISTORY_INTERVAL)


# ---------------------------------------------------------------------------------------------
# compiling for a GPU without one
# ---------------------------------------------------------------------------------------------
def campaign_ptx(stack: Stack, cc=(9, 0)) -> str:
    """PTX of :func:`campaign_kernel`, the whole flight included, for the argument types of ``stack``
    (:func:`kernel_args`) and compute capability ``cc``, without a GPU (:func:`compile_ptx`)."""
    from numba import typeof

    return compile_ptx(campaign_kernel, tuple(typeof(a) for a in kernel_args(stack)), cc)


def assemble_ptx(ptx: str, cc=(9, 0)) -> tuple[int, str]:
    """Assemble PTX into machine code (a cubin) for compute capability ``cc`` with nvJitLink, the CUDA
    toolkit's linker and its ptxas (the [gpu] extra; no GPU or driver needed). Returns (cubin bytes,
    ptxas's report of the kernel's resources: registers, stack, constant memory, spills)."""
    from cuda.bindings import nvjitlink
    from cuda.pathfinder import load_nvidia_dynamic_lib

    load_nvidia_dynamic_lib("nvJitLink")
    opts = [f"-arch=sm_{cc[0]}{cc[1]}", "-verbose"]
    handle = nvjitlink.create(len(opts), opts)
    try:
        data = ptx.encode()
        nvjitlink.add_data(handle, nvjitlink.InputType.PTX, data, len(data), "campaign_kernel")
        nvjitlink.complete(handle)
        size = nvjitlink.get_linked_cubin_size(handle)
        log = bytearray(nvjitlink.get_info_log_size(handle))
        nvjitlink.get_info_log(handle, log)
    finally:
        nvjitlink.destroy(handle)
    lines = log.decode(errors="replace").replace("\x00", "").splitlines()
    # the kernel's lines are the last of their kind (a helper function's come first)
    props = [ln.split(":", 1)[-1].strip() for ln in lines if ln.startswith("info") and "registers" in ln]
    frame = [ln.replace("ptxas", "").strip(" .") for ln in lines if "bytes stack frame" in ln]
    return size, "; ".join(props[-1:] + frame[-1:])


def parse_resources(report: str) -> dict:
    """The numbers of :func:`assemble_ptx`'s report: registers (per thread), stack, spill stores and
    spill loads (bytes per thread); a missing one is 0."""
    import re

    def num(pattern):
        m = re.search(pattern, report)
        return int(m.group(1)) if m else 0

    return {"registers": num(r"(\d+) registers"), "stack_bytes": num(r"(\d+) bytes stack frame"),
            "spill_store_bytes": num(r"(\d+) bytes spill stores"), "spill_load_bytes": num(r"(\d+) bytes spill loads")}


def residency(registers: int, threads_per_block: int = THREADS_PER_BLOCK) -> int:
    """Threads of a kernel one streaming multiprocessor of compute capability 8.x/9.x holds at once,
    as its registers allow: 65 536 registers an SM, given out per warp (32 threads) in units of 256,
    whole blocks, at most 2048 threads and 32 blocks an SM (the CUDA occupancy rules)."""
    if registers < 1 or threads_per_block < 1:
        raise ValueError(f"registers {registers}, threads_per_block {threads_per_block}: both must be positive")
    per_warp = -(-registers * 32 // 256) * 256
    warps_per_block = -(-threads_per_block // 32)
    blocks = min(32, (65536 // per_warp) // warps_per_block, 2048 // threads_per_block)
    return blocks * threads_per_block


def compile_ptx(fn, signature, cc=(9, 0)) -> str:
    """PTX of the CUDA kernel ``fn`` (``signature``: a string or a tuple of numba argument types) for
    compute capability ``cc``, on a machine without a GPU or
    driver (numba-cuda with the CUDA toolkit's NVVM and NVRTC libraries, ``pip install
    'apollo-descent[gpu]'``).

    numba-cuda compiles a device function (every ``@kernel`` function a kernel calls) for the
    compute capability of the current device, which it asks the driver for; here it is told ``cc``
    instead, for the duration of this compile only."""
    from types import SimpleNamespace

    import numba.cuda.dispatcher as dispatcher

    saved = dispatcher.get_current_device
    dispatcher.get_current_device = lambda: SimpleNamespace(compute_capability=tuple(cc))
    try:
        ptx, _ = cuda.compile_ptx(fn, signature, cc=tuple(cc))
    finally:
        dispatcher.get_current_device = saved
    return ptx
