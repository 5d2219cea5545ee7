"""The one compilation decorator of the package.

Every compiled routine is written once, in the numba-compatible subset of Python, and decorated
with :func:`kernel`. Setting the environment variable ``APOLLO_DESCENT_NOJIT=1`` before the
package is imported runs the very same functions as plain Python (for debugging and coverage).

Compiled code is cached on disk (``numba.njit(cache=True)``). numba keys its cache on the source
file of each function only, so an edit to a helper in another module would not invalidate the
closed loop that calls it. The cache therefore lives in a directory named after a hash of all the
package's sources (``~/.cache/apollo-descent/numba/<hash>``, or ``$APOLLO_DESCENT_CACHE``), so any
change to the package recompiles everything once. ``NUMBA_CACHE_DIR`` set by the user wins.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

NOJIT = (os.environ.get("APOLLO_DESCENT_NOJIT", "").strip().lower() in ("1", "true", "yes", "on")
         or os.environ.get("APOLLO_DESCENT_JIT", "").strip().lower() == "off")

_PKG = Path(__file__).resolve().parent
_cache_dir: Path | None = None
COMPILE_MESSAGE = "compiling flight software (first run only, cached afterwards)..."
_notice_stream = None  # where to announce a compile before the next flight (the CLI's stderr)
_loop_ready = False  # the closed loop was found compiled (or compiled) by this process
_lanes_report: dict | None = None  # what this process's compile in parallel lanes reported (jit_lanes.py)


def source_hash() -> str:
    """Hash of every .py file of the package (names and contents)."""
    h = hashlib.sha1()
    for p in sorted(_PKG.rglob("*.py")):
        h.update(str(p.relative_to(_PKG)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where compiled kernels are cached for this exact version of the sources."""
    global _cache_dir
    if _cache_dir is None:
        if os.environ.get("NUMBA_CACHE_DIR"):
            _cache_dir = Path(os.environ["NUMBA_CACHE_DIR"])
        else:
            base = os.environ.get("APOLLO_DESCENT_CACHE") or os.path.join(
                os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "apollo-descent", "numba")
            _cache_dir = Path(base) / source_hash()
    return _cache_dir


def cache_is_warm() -> bool:
    """True when compiled kernels for these sources are already on disk."""
    d = cache_dir()
    return d.is_dir() and any(d.rglob("*loop*.nbi"))


def loop_is_compiled() -> bool:
    """True when the closed loop's top kernel (``sim.loop.fly_kernel``, written to the cache only
    after every kernel it calls) is on disk: a flight then starts at once."""
    d = cache_dir()
    return d.is_dir() and any(d.rglob("loop.fly_kernel-*.nbi"))


# ---------------------------------------------------------------------------------------------
# the first run on a machine (issue 20, "first start"): plain Python now, the compiled code built
# in the background for the next runs
# ---------------------------------------------------------------------------------------------
#: ``APOLLO_DESCENT_JIT``: ``auto`` (the default: a command that flies one R-695 descent flies it as
#: plain Python while the compile cache is cold, and has the cache built in the background), ``on``
#: (always compile first and wait), ``off`` (plain Python, as ``APOLLO_DESCENT_NOJIT=1``)
JIT_MODES = ("auto", "on", "off")
PLAIN_FIRST_MESSAGE = ("first run of this version: this flight runs as plain Python (the same numbers, "
                       "about a second); the compiled flight software is being built in the background "
                       "for later runs and campaigns (a minute or two, once; log: {log})")
PLAIN_FIRST_UNBUILT = ("first run of this version: this flight runs as plain Python (the same numbers, about a "
                       "second); no background build was started ('python -m apollo_descent.jit --build' compiles "
                       "the flight software)")
BUILD_LOCK = "building.pid"
BUILD_LOG = "build.log"
plain_first = False  # set by :func:`use_plain_python_first` (this process flies as plain Python)


def jit_mode() -> str:
    """The ``APOLLO_DESCENT_JIT`` setting (``auto`` when unset); a bad value is an InputError."""
    from .errors import InputError

    mode = os.environ.get("APOLLO_DESCENT_JIT", "").strip().lower() or "auto"
    if mode not in JIT_MODES:
        raise InputError(f"APOLLO_DESCENT_JIT: {mode!r} is not a mode; allowed: {', '.join(JIT_MODES)}")
    return mode


def _kernels_imported() -> bool:
    """True once a module of the package other than this one, errors, units and the command line
    is imported (one that may define a kernel)."""
    import sys

    light = {"apollo_descent", __name__, "apollo_descent.errors", "apollo_descent.units"}
    return any(m.startswith("apollo_descent.") and m not in light and not m.startswith("apollo_descent.cli")
               for m in sys.modules)


def use_plain_python_first() -> bool:
    """Decide, before any kernel is defined, whether this process runs as plain Python because the
    cache is cold (mode ``auto``); True when it does (:data:`NOJIT` is then set). Only the command
    line calls this, for commands that fly one R-695 descent: the plain-Python flight is the same
    code and gives bit-identical numbers (tools/compare_flights.py), about 250 times slower than
    the compiled one but well under the compile's minute."""
    global NOJIT, plain_first, borrowed, held, by_reference
    if NOJIT or jit_mode() != "auto" or os.environ.get("NUMBA_CACHE_DIR") or _kernels_imported():
        return False
    try:
        if loop_is_compiled():
            return False
    except OSError:
        return False
    NOJIT = plain_first = True
    borrowed, held, by_reference = _plain_borrow()
    import numpy as np

    np.seterr(divide="ignore", invalid="ignore", over="ignore")  # numba's float semantics: no warnings
    return True


def build_in_background() -> Path | None:
    """Start ``python -m apollo_descent.jit --build`` detached (lower priority), unless one is
    already running for this cache; returns its log file, or None when none could be started."""
    import subprocess
    import sys

    d = cache_dir()
    try:
        d.mkdir(parents=True, exist_ok=True)
        lock = d / BUILD_LOCK
        if lock.exists():
            try:
                os.kill(int(lock.read_text().strip() or "0"), 0)
                return d / BUILD_LOG  # a build is under way
            except (ValueError, OSError):
                lock.unlink(missing_ok=True)  # a stale lock (the builder died)
        log = d / BUILD_LOG
        env = dict(os.environ, APOLLO_DESCENT_JIT="on")
        env.pop("APOLLO_DESCENT_NOJIT", None)
        with open(log, "w") as out:
            proc = subprocess.Popen([sys.executable, "-m", "apollo_descent.jit", "--build"], stdin=subprocess.DEVNULL,
                                    stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                    preexec_fn=(lambda: os.nice(10)) if hasattr(os, "nice") else None)
        lock.write_text(str(proc.pid))
        return log
    except OSError:
        return None


def build() -> None:
    """Compile the closed loop and the campaign batch kernel into the cache (what the background
    build of the first run does; ``python -m apollo_descent.jit --build``)."""
    import time

    t0 = time.perf_counter()
    try:
        from .campaign import batch
        from .campaign.dispersions import load_spec
        from .campaign.runner import CAMPAIGN_HISTORY_INTERVAL
        from .sim.run import fly_scenario
        from .sim.scenario import load_scenario, read_scenario_file

        fly_scenario(load_scenario("apollo11"))
        how = f"in {_lanes_report['lanes']} parallel lanes (jit_lanes.py)" if _lanes_report else "in one process"
        print(f"closed loop compiled in {time.perf_counter() - t0:.1f} s {how}", flush=True)
        raw, src = read_scenario_file("apollo11")
        batch.fly_batch(raw, src, load_spec("apollo11").raw, 1, [0, 1], CAMPAIGN_HISTORY_INTERVAL)
        print(f"campaign kernel compiled; {time.perf_counter() - t0:.1f} s in all", flush=True)
    finally:
        try:
            (cache_dir() / BUILD_LOCK).unlink(missing_ok=True)
        except OSError:
            pass


def announce_compile(stream) -> bool:
    """Print the compile notice on ``stream`` when numba's cache of the closed loop is cold
    (:func:`cache_is_warm`); True when printed. Never raises: a cache that cannot be inspected
    counts as cold."""
    if NOJIT:
        return False
    try:
        warm = cache_is_warm()
    except OSError:
        warm = False
    if warm:
        return False
    print(COMPILE_MESSAGE, file=stream, flush=True)
    return True


def announce_compile_before_first_flight(stream) -> None:
    """Have the next closed-loop flight announce a cold-cache compile on ``stream`` first (None:
    no notice). The CLI sets this once per command: the notice then comes only when a flight is
    really about to start, after every input has been checked."""
    global _notice_stream
    _notice_stream = stream


def before_flight() -> None:
    """Called by :func:`apollo_descent.sim.run.fly_scenario` (and the campaign batches) before the
    compiled loop runs: the compile notice, and on a cold cache the compile in parallel lanes
    (:func:`apollo_descent.jit_lanes.compile_loop`; the flight's own call then finds it cached)."""
    global _notice_stream, _loop_ready, _lanes_report
    if _notice_stream is not None:
        stream, _notice_stream = _notice_stream, None
        announce_compile(stream)
    if NOJIT or _loop_ready:
        return
    try:
        cold = not loop_is_compiled()
    except OSError:
        cold = False
    if cold:  # compile the loop's independent parts in parallel processes first (jit_lanes.py)
        from . import jit_lanes

        _lanes_report = jit_lanes.compile_loop()
    _loop_ready = True


def _configure_numba(numba) -> None:
    _lock_cache_saves()
    if not os.environ.get("NUMBA_CACHE_DIR"):
        d = cache_dir()
        try:
            if not d.exists():
                _prune(d.parent, keep=4)
            d.mkdir(parents=True, exist_ok=True)
            numba.config.CACHE_DIR = str(d)
        except OSError:
            pass  # unwritable home: numba falls back to its own locations


def _lock_cache_saves() -> None:
    """Have numba write its cache entries one process at a time.

    numba saves an entry by reading the function's index, picking the first free data-file number,
    writing the index and then the data (``numba.core.caching.IndexDataCacheFile.save``). Two
    processes that save two versions of one function at once (the lanes of a parallel compile,
    jit_lanes.py, or two campaigns started together on a cold cache) can both pick the same number:
    one index entry is lost, or worse, an entry points at the other version's code. Here the save
    holds an exclusive ``flock`` on ``.save.lock`` in the function's cache directory. Where there is
    no ``fcntl`` (Windows), or numba's class changed, nothing is patched."""
    try:
        import fcntl

        from numba.core import caching

        cls = caching.IndexDataCacheFile
        save = cls.save
    except (ImportError, AttributeError):
        return
    if getattr(cls, "_apollo_descent_locked", False):
        return

    def locked_save(self, key, data):
        with open(os.path.join(self._cache_path, ".save.lock"), "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            try:
                return save(self, key, data)
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)

    cls.save = locked_save
    cls._apollo_descent_locked = True


def _prune(parent: Path, keep: int) -> None:
    """Remove the caches of older source versions, keeping the ``keep`` most recently used."""
    import shutil

    if not parent.is_dir() or os.environ.get("APOLLO_DESCENT_CACHE"):
        return
    dirs = sorted((p for p in parent.iterdir() if p.is_dir() and len(p.name) == 16), key=lambda p: p.stat().st_mtime)
    for old in dirs[:-keep] if len(dirs) > keep else []:
        shutil.rmtree(old, ignore_errors=True)


def _one_version_per_type(dispatcher):
    """Compile ``dispatcher`` for the plain types of its arguments when another kernel calls it.

    numba compiles a callee for the exact types at each call site, and a constant integer (an
    event code such as ``EV_CONTACT``, a slot index such as ``I_SNAP_UP``) is a distinct literal
    type: ``record_event`` was compiled 13 times, once per event code, each version then
    optimized again inside every caller's module (the cold compile). Here the literal types are
    taken for their plain types (``Literal[int](16)`` -> ``int64``) before numba looks for a
    version, so one version serves every constant. The compiled code is the same function of the
    same values (only branches numba could prune on a known constant are kept), so flights do not
    change.
    """
    from numba.core import types

    get_call_template = dispatcher.get_call_template

    def plain_types(args, kws):
        return get_call_template(tuple(types.unliteral(a) for a in args),
                                 {k: types.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = plain_types
    return dispatcher


def _define_borrow():
    """The compiled ``borrowed``, ``held`` and ``by_reference`` (see the comment below)."""
    from numba.core import cgutils, types
    from numba.extending import intrinsic

    def strip(context, builder, ty, val):
        if isinstance(ty, types.Array):
            ary = context.make_array(ty)(context, builder, value=val)
            ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
            ary.parent = cgutils.get_null_value(ary.parent.type)
            return ary._getvalue()
        if isinstance(ty, types.BaseTuple):
            for i, t in enumerate(ty):
                val = builder.insert_value(val, strip(context, builder, t, builder.extract_value(val, i)), i)
        return val

    @intrinsic
    def borrowed_(typingctx, x):
        def codegen(context, builder, sig, args):
            return strip(context, builder, sig.args[0], args[0])

        return x(x), codegen

    @intrinsic
    def held_(typingctx, x):
        def codegen(context, builder, sig, args):
            return context.get_dummy_value()

        return types.none(x), codegen

    @intrinsic
    def by_reference_(typingctx, x):
        if not isinstance(x, types.BaseNamedTuple):
            return None
        rec = types.Record.make_c_struct(list(zip(x.fields, x, strict=True)))

        def codegen(context, builder, sig, args):
            rt = sig.return_type
            ptr = cgutils.alloca_once(builder, context.get_data_type(rt))  # in the caller's frame
            base = builder.bitcast(ptr, cgutils.voidptr_t)
            for i, name in enumerate(sig.args[0].fields):
                at = builder.gep(base, [context.get_constant(types.intp, rt.offset(name))])
                at = builder.bitcast(at, context.get_data_type(rt.typeof(name)).as_pointer())
                context.pack_value(builder, rt.typeof(name), builder.extract_value(args[0], i), at)
            return ptr

        return rec(x), codegen

    return borrowed_, held_, by_reference_


# ``borrowed(x)``, in compiled code: ``x`` (an array, or a tuple of arrays and numbers, nested) with
# the same types, its arrays viewing the same memory but carrying no reference count (a NULL
# meminfo). numba counts a reference (a call of ``NRT_incref``/``NRT_decref``, an atomic add) each
# time a function binds an array, a view of one or a member of a NamedTuple; on such a view the call
# finds NULL and returns. The views are valid only while their owner lives: the caller keeps the
# owner bound and marks the end of the views' use with ``held(owner)`` (which does nothing else).
# ``by_reference(x)``, in compiled code: the NamedTuple of numbers ``x`` copied once into a record in
# the caller's stack frame, fields read by the same names. numba passes a NamedTuple to a function
# as all its members (the 100 onboard constants: 100 words through the stack at every call, at every
# level of the SERVICER's calls), a record as one pointer. Valid while the caller's frame lives.
# Plain Python (NOJIT): the identity, and nothing.
def _plain_borrow():
    """``borrowed``, ``held`` and ``by_reference`` as plain Python: the identity, and nothing."""
    def borrowed(x):
        return x

    def held(x):
        return None

    def by_reference(x):
        return x

    return borrowed, held, by_reference


borrowed, held, by_reference = _plain_borrow() if NOJIT else _define_borrow()


def kernel(fn=None, **options):
    """Compile ``fn`` with ``numba.njit(cache=True)``, or return it unchanged when NOJIT is set.

    Usable bare (``@kernel``) or with numba options (``@kernel(inline="always")``).

    Inlining, two kinds. ``forceinline=True`` has LLVM inline the compiled function into each
    caller (numba's ``alwaysinline``): the closed loop's per-tick and per-DAP-cycle kernels use it,
    and its once-per-pass ones that have a single call site,
    since a call passes every array as its 7-9 machine words and every NamedTuple of floats as all
    its floats (``PlantParams``: 35), which a call of ``truth_substep`` moved through the stack each
    tick; the callee's own reference counting was pruned before it is inlined. ``inline="always"``
    is numba's inlining of its own IR: the arguments become new variables, whose references numba
    counts at each execution whenever the body branches; it suits small helpers called rarely.
    """

    def wrap(f):
        if NOJIT:
            return f
        import numba

        _configure_numba(numba)
        opts = {"cache": True, "nogil": True, "error_model": "numpy"}
        opts.update(options)
        return _one_version_per_type(numba.njit(**opts)(f))

    if fn is not None:
        return wrap(fn)
    return wrap


if __name__ == "__main__":
    import sys as _sys

    if _sys.argv[1:] != ["--build"]:
        raise SystemExit("usage: python -m apollo_descent.jit --build   (fill the compile cache)")
    from apollo_descent.jit import build as _build  # the package's module, not this __main__ copy

    _build()
