"""Campaign runs in compiled batches: a batch of dispersed runs packed into arrays and flown in one
compiled call, its campaign rows written from the output arrays.

A batch goes through four steps (:func:`fly_batch`; :func:`prepare_batch` does the first three):

1. **Draw.** The inputs of all the batch's runs are drawn at once
   (:func:`apollo_descent.campaign.dispersions.draw_batch`): each run keeps its own stream (the i-th
   child of the master seed, ``run_seeds``), the objects around the streams are what is vectorised
   (the SeedSequence words of all runs computed together, one reused generator set to each run's
   state, a run's plain normals and uniforms in one call per stretch of the spec, the scaling done
   for all runs at once). The values are :func:`apollo_descent.campaign.runner.fly_run`'s bit for bit.
2. **Scenario values.** Each run's numbers are written into the base scenario's validated values (the
   touched sections copied) and checked with the scenario's own range checks
   (``sim.scenario._check_physics``), instead of validating the whole raw table again for every run.
   Where a dispersed key feeds a value that the scenario derives from others (the mass estimate from a
   pad MASS word, a choice of a flag or a string, the targets' jerk consistency), every run takes the
   full :func:`build_scenario` instead (:func:`prepare_runs`): the result is the same, only slower.
3. **Pack.** :class:`_Packer` computes per run only the parts of
   :func:`apollo_descent.sim.run.flight_inputs` that the dispersed keys reach (with flight_inputs' own
   functions) and shares the rest; a guard compares one run of each batch with flight_inputs itself.
   The per-run inputs are stacked along a run axis (plant and radar parameters as rows of a matrix,
   the start state, IMU errors, targets), the ones all runs share (constants, crew script, terrain,
   dropouts) are passed once.
4. **Fly and tabulate.** :func:`fly_many` flies every run of the stack through the loop's own
   ``fly_kernel`` in one compiled call (:func:`fly_many_parallel`: on numba's threads);
   :func:`rows_from_arrays` computes the campaign columns of all runs at once from the INFO, event and
   alarm arrays (the columns of :func:`apollo_descent.sim.outputs.result_row`, the same numbers: a test
   compares them with the per-run path bit for bit), and the Arrow table is built from those arrays.
"""

from __future__ import annotations

import numpy as np

from ..jit import NOJIT, kernel
from ..lgc.interface import new_io
from ..lgc.memory import new_state
from ..sim import loop as L  # noqa: N812
from ..sim import outputs as O  # noqa: N812
from ..sim import run as R  # noqa: N812
from ..sim.outputs import CAMPAIGN_EVENT_COLUMNS, EVENTS
from ..sim.run import (
    ALARM_ROWS,
    CRASH_HORIZONTAL,
    CRASH_TILT,
    CRASH_VERTICAL,
    EVENT_ROWS,
    GEAR_HORIZONTAL,
    GEAR_TILT,
    GEAR_VERTICAL,
)
from ..sim.scenario import Scenario, _check_physics

if NOJIT:
    def to_fixed_tuple(a, n):
        return tuple(a[:n])

    def prange(n):
        return range(n)
else:
    from numba import prange
    from numba.np.unsafe.ndarray import to_fixed_tuple

N_PLANT = len(L.PlantParams._fields)
N_RADAR = len(L.RadarParams._fields)
#: the rows of a flight's event array (sim/outputs.py EV_NCOL columns) and alarm array, as a single flight has
N_EV, N_AL = EVENT_ROWS, ALARM_ROWS

_new_io = kernel(new_io)  # the flight computer's fresh boundary and memory, made inside the compiled batch
_new_state = kernel(new_state)
_new_work = kernel(L.new_work)  # and the flight's own arrays


def _fly_many(K, PARR, RARR, TGB, TGA, IGN, ABSC, SLOPE, START, CREW, TERR, NH, HIST, EV, AL, INFO, GL, COUNTS):
    """Fly runs 0..n-1 of a stack, each through ``sim.loop.fly_kernel`` with its own fresh computer and arrays.

    PARR (n, N_PLANT), RARR (n, N_RADAR): PlantParams and RadarParams as rows; TGB, TGA (n, 5, 3), IGN (n, 6);
    START = (TLAND (n,), S_TLAND, R0, V0, DR0, DV0 (n, 3), IMUERR (n, 10), DROP (m, 2) shared); NH (n,) the
    history rows each run may fill of HIST (n, rows, H_NCOL); EV (n, N_EV, EV_NCOL), AL (n, N_AL, 2),
    INFO (n, I_N), GL (n, 0, G_NCOL); COUNTS (n, 4) gets (history rows, events, alarms, passes)."""
    TLAND, S, R0, V0, DR0, DV0, IMU, DROP = START
    for r in prange(PARR.shape[0]):
        P = L.PlantParams(*to_fixed_tuple(PARR[r], N_PLANT))
        RDR = L.RadarParams(*to_fixed_tuple(RARR[r], N_RADAR))
        PAD = L.PadLoad(TGB[r], TGA[r], IGN[r], ABSC, SLOPE)
        FL = L.Start(TLAND[r], S[r], R0[r], V0[r], DR0[r], DV0[r], IMU[r], DROP)
        REC = L.Recording(HIST[r, :NH[r]], EV[r], AL[r], INFO[r], GL[r])
        nh, nev, nal, ngl = L.fly_kernel(K, P, RDR, PAD, FL, CREW, TERR, REC, _new_io(), _new_state(), _new_work(CREW))
        COUNTS[r, 0] = nh
        COUNTS[r, 1] = nev
        COUNTS[r, 2] = nal
        COUNTS[r, 3] = ngl


def _renamed(fn, name: str):
    """``fn`` under another name (same code, globals and defaults).

    numba keys its disk cache on a function's module, qualified name and first line and on the
    argument types, not on the compile options: compiled from one function, the serial and the
    threaded batch kernel share one cache entry, and whichever was compiled first is loaded for
    both (measured: the "threads" engine flew 100 runs in 0.23 s of wall and 0.23 s of CPU time on
    2 cores, the serial kernel; or the default engine ran on numba's threads inside each worker
    process). Under its own name the threaded kernel has its own entry."""
    import types

    g = types.FunctionType(fn.__code__.replace(co_name=name, co_qualname=name), fn.__globals__, name,
                           fn.__defaults__, fn.__closure__)
    g.__qualname__, g.__doc__, g.__module__ = name, fn.__doc__, fn.__module__
    return g


#: one core (campaign workers are processes); the same source with numba's threads over the runs
fly_many = kernel(_fly_many)
fly_many_parallel = _fly_many if NOJIT else kernel(parallel=True)(_renamed(_fly_many, "_fly_many_on_threads"))


class Stack:
    """The per-run loop inputs of a batch, stacked along a run axis (see :func:`fly_many`)."""

    def __init__(self, inputs: list):
        """``inputs``: one ``((K, P, RDR, PAD, FL, CREW, TERR), nh_max)`` per run (sim.run.flight_inputs),
        all with the same shared inputs (:func:`shared_key`)."""
        (K, _, _, PAD, FL, CREW, TERR), _ = inputs[0]
        self.K, self.CREW, self.TERR, self.ABSC, self.SLOPE, self.DROP = K, CREW, TERR, PAD.ABSC, PAD.SLOPE, FL.DROP
        n = len(inputs)
        self.n = n
        self.PARR = np.array([x[0][1] for x in inputs], dtype=float).reshape(n, N_PLANT)
        self.RARR = np.array([x[0][2] for x in inputs], dtype=float).reshape(n, N_RADAR)
        self.TGB = np.array([x[0][3].TGB for x in inputs], dtype=float)
        self.TGA = np.array([x[0][3].TGA for x in inputs], dtype=float)
        self.IGN = np.array([x[0][3].IGN for x in inputs], dtype=float)
        fl = [x[0][4] for x in inputs]
        self.START = (np.array([f.TLAND for f in fl], dtype=float), *(np.array([getattr(f, k) for f in fl], dtype=float)
                      for k in ("S_TLAND", "R0", "V0", "DR0", "DV0", "IMUERR")), self.DROP)
        self.NH = np.array([x[1] for x in inputs], dtype=np.int64)

    def outputs(self):
        """The stack's output arrays, a row per run, NaN until flown: (HIST, EV, AL, INFO, GL, COUNTS)."""
        n = self.n
        return (np.full((n, int(self.NH.max()), O.H_NCOL), np.nan), np.full((n, N_EV, O.EV_NCOL), np.nan),
                np.full((n, N_AL, 2), np.nan), np.full((n, O.I_N), np.nan), np.full((n, 0, O.G_NCOL), np.nan),
                np.zeros((n, 4), dtype=np.int64))

    def fly(self, parallel: bool = False):
        """Fly the stack; returns (HIST, EV, AL, INFO, COUNTS)."""
        HIST, EV, AL, INFO, GL, COUNTS = self.outputs()
        fn = fly_many_parallel if parallel else fly_many
        fn(self.K, self.PARR, self.RARR, self.TGB, self.TGA, self.IGN, self.ABSC, self.SLOPE, self.START, self.CREW,
           self.TERR, self.NH, HIST, EV, AL, INFO, GL, COUNTS)
        return HIST, EV, AL, INFO, COUNTS


def shared_key(inp) -> tuple:
    """What the runs of one stack must have in common (the inputs :class:`Stack` passes once)."""
    (K, _, _, PAD, FL, CREW, TERR), _ = inp
    arrays = (PAD.ABSC, PAD.SLOPE, FL.DROP, *CREW, *TERR)
    return (tuple(K), *((a.shape, a.tobytes()) for a in arrays))


# ---------------------------------------------------------------------------------------------
# the campaign columns from the output arrays (sim/outputs.py result_row, for all runs at once)
# ---------------------------------------------------------------------------------------------
_CODE = {name: i for i, name in enumerate(EVENTS)}


def _alarm_code(c: int) -> str:
    """A program alarm's name as a Result writes it (sim/run.py build_result): 1401 octal for 401."""
    return f"{c:05o}" if c == 401 else f"{c}"


def outcomes(INFO) -> np.ndarray:
    """The outcome name of each run (sim/run.py build_result), from INFO (n, I_N)."""
    out = INFO[:, O.I_OUTCOME]
    vv, vh, tilt = np.abs(INFO[:, O.I_VV]), INFO[:, O.I_VH], INFO[:, O.I_TILT]
    with np.errstate(invalid="ignore"):
        crashed = (vv > CRASH_VERTICAL) | (vh > CRASH_HORIZONTAL) | (tilt > CRASH_TILT)
        hard = (vv > GEAR_VERTICAL) | (vh > GEAR_HORIZONTAL) | (tilt > GEAR_TILT)
    landed = np.where(crashed, "crashed", np.where(hard, "hard_landing", "landed"))
    return np.where(out == O.OUT_LANDED, landed, np.where(out == O.OUT_PROP, "out_of_propellant", "aborted"))


def rows_from_arrays(EV, AL, INFO, COUNTS) -> dict:
    """The outcome columns of :func:`apollo_descent.sim.outputs.result_row` for a stack of flights:
    {column: array or list (n,)}, in result_row's order."""
    n = INFO.shape[0]
    outcome = outcomes(INFO)
    nev, nal = COUNTS[:, 1], COUNTS[:, 2]
    valid = np.arange(EV.shape[1])[None, :] < nev[:, None]
    code = np.where(valid, EV[:, :, 0], -1.0)
    t_ev = EV[:, :, 1]
    renamed = np.isin(outcome, ("crashed", "out_of_propellant"))  # their touchdown is named impact

    def first_t(name):
        """The time of each run's first event called ``name`` (a Result sorts its events by time)."""
        if name == "touchdown":
            match = (code == _CODE["touchdown"]) & ~renamed[:, None]
        elif name == "impact":
            match = (code == _CODE["impact"]) | ((code == _CODE["touchdown"]) & renamed[:, None])
        else:
            match = code == _CODE[name]
        t = np.where(match, t_ev, np.inf).min(axis=1)
        return np.where(np.isfinite(t), t, np.nan)

    times = {name: first_t(name) for name in set(CAMPAIGN_EVENT_COLUMNS) | {"p64", "throttle_recovery"}}
    # alarm lists: the distinct codes of each run, sorted as strings, joined
    a_valid = np.arange(AL.shape[1])[None, :] < nal[:, None]
    a_codes = np.where(a_valid, AL[:, :, 0], np.nan)
    uniq = np.unique(a_codes[a_valid]).astype(np.int64) if a_valid.any() else np.zeros(0, np.int64)
    member = (a_codes[:, :, None] == uniq[None, None, :].astype(float)).any(axis=1)  # (n, n_codes)
    names = [_alarm_code(int(c)) for c in uniq]
    sets, inverse = np.unique(member, axis=0, return_inverse=True) if n else (np.zeros((0, len(uniq))), [])
    text = [",".join(sorted(nm for nm, m in zip(names, row, strict=True) if m)) for row in sets]
    alarms = [text[int(i)] for i in np.asarray(inverse).reshape(-1)]
    cols = {
        "outcome": [str(x) for x in outcome], "error": [""] * n,
        "vertical_velocity_mps": INFO[:, O.I_VV], "horizontal_velocity_mps": INFO[:, O.I_VH],
        "tilt_deg": INFO[:, O.I_TILT], "miss_distance_m": INFO[:, O.I_MISS],
        "landing_downrange_m": INFO[:, O.I_SNAP_TD + 1], "landing_crossrange_m": INFO[:, O.I_SNAP_TD + 2],
        "propellant_remaining_kg": INFO[:, O.I_PROP_LEFT], "propellant_used_kg": INFO[:, O.I_PROP_USED],
        "alarms": alarms, "n_alarms": nal.astype(np.int64),
        "nav_alt_err_p64_m": INFO[:, O.I_NAV_ALT_P64],
        "throttle_duration_s": times["p64"] - times["throttle_recovery"],
    }
    for name in CAMPAIGN_EVENT_COLUMNS:
        cols[f"t.{name}"] = times[name]
    return cols


# ---------------------------------------------------------------------------------------------
# a batch of a campaign
# ---------------------------------------------------------------------------------------------
def _fast_keys_ok(spec, base) -> bool:
    """Whether every dispersed key may be written straight into the base scenario's values (step 2 of
    the module docstring); otherwise each run takes the full scenario build."""
    from ..sim.scenario import SCHEMA

    has_pad_mass = base.values["vehicle"].get("mass_estimate") is not None
    for d in spec.items:
        kind = SCHEMA[d.section][d.name][0]
        if kind in ("str", "bool", "int") or d.section == "targets":
            return False
        if d.key in ("vehicle.mass_estimate",) or (has_pad_mass and d.key in ("vehicle.mass",
                                                                                 "vehicle.mass_estimate_error")):
            return False
    return True


def _values_with(base, drawn: dict, sections=None) -> dict:
    """The base scenario's values with the drawn numbers written in. The sections written to (and
    ``sections``) are copied, vectors too; the others are the base's own tables, shared, which the
    range checks only read (sim.scenario._check_physics fills defaults the base has filled already)."""
    values = dict(base.values)
    for sec in sections or ():
        values[sec] = dict(values[sec])
    for key, value in drawn.items():
        sec, rest = key.split(".", 1)
        tbl = values[sec]
        if tbl is base.values[sec]:
            tbl = values[sec] = dict(tbl)
        if rest.endswith("]"):
            name, idx = rest[:-3], int(rest[-2])
            vec = list(tbl[name])
            vec[idx] = float(value)
            tbl[name] = vec
        else:
            tbl[rest] = float(value)
    return values


def _check(values: dict, K) -> None:
    """The scenario's range checks on ready values (sim.scenario._check_physics, which also derives a
    few defaults: here all are derived already, and a pad MASS's derived estimate error is kept)."""
    if values["vehicle"].get("mass_estimate") is not None:
        values = {**values, "vehicle": {**values["vehicle"], "mass_estimate": None}}
    _check_physics(values, K)


def prepare_runs(scenario_raw, scenario_source, spec_raw, seed, run_ids, history_interval):
    """Draw and pack the runs of a batch one at a time: (ids, noise seeds, drawn dicts, flight inputs or error
    text). The reference of :func:`prepare_batch`, and the path of a spec that needs the full scenario build."""
    from ..sim.run import flight_inputs
    from ..sim.scenario import Scenario
    from .dispersions import draw
    from .runner import _Worker, run_seeds, scenario_for_run

    base, spec, nominal = _Worker.get(scenario_raw, scenario_source, spec_raw)
    fast = _fast_keys_ok(spec, base)
    out = []
    for i in run_ids:
        draw_ss, noise = run_seeds(seed, i)
        try:
            if fast:
                drawn = draw(spec, np.random.default_rng(draw_ss), nominal)
                values = _values_with(base, drawn, ("sim",))
                values["sim"]["seed"] = noise
                values["sim"]["history_interval"] = float(history_interval)
                _check(values, base.K)
                sc = Scenario(name=base.name, description=base.description, constants_name=base.constants_name,
                              K=base.K, values=values, source=base.source)
            else:
                sc, drawn, noise = scenario_for_run(scenario_raw, scenario_source, spec_raw, seed, i,
                                                    history_interval)
            out.append((int(i), noise, drawn, flight_inputs(sc)))
        except Exception as exc:  # noqa: BLE001 - a failing run is data, the campaign goes on
            out.append((int(i), noise, None, f"{type(exc).__name__}: {exc}"))
    return out


#: the sections whose keys sim.run.flight_inputs reads only through plant_params, radar_params and
#: imu_errors (per run, cheap), initial_state and initial_nav_errors (per run when orbit, site or
#: navigation keys are dispersed) and target_arrays (per run when ignition keys are): a batch whose
#: dispersed keys all lie in them packs each run from those parts and shares the rest (crew script,
#: terrain, pad terrain model, dropouts, targets), see _Packer
_PACK_SECTIONS = ("vehicle", "sim", "crew", "radar", "navigation", "site", "orbit", "ignition")


class _Packer:
    """Packs the runs of one batch's fast path (:func:`prepare_batch`) into a :class:`Stack`, computing per
    run only the parts of :func:`apollo_descent.sim.run.flight_inputs` that its dispersed keys reach.

    A guard: the first run packed by this class (the batch's second run) is also packed by flight_inputs
    itself and the two are compared bit for bit; when they differ (flight_inputs has changed in a way this
    class does not follow), every run of the batch takes flight_inputs."""

    def __init__(self, base, spec):
        from ..sim.scenario import SCHEMA

        secs = {d.section for d in spec.items}
        self.usable = secs <= set(_PACK_SECTIONS) and all(SCHEMA[d.section][d.name][0] != "internal"
                                                            for d in spec.items)
        self.state = bool(secs & {"orbit", "site"}) or base.values["orbit"].get("tland_after_tig") is not None
        self.nav = self.state or "navigation" in secs
        self.ign = "ignition" in secs
        self.shared = None
        self.guarded = False  # whether a run of this batch packed here has been compared with flight_inputs

    def pack(self, sc):
        """((K, P, RDR, PAD, FL, CREW, TERR), nh_max) of ``sc``, as flight_inputs(sc) gives it."""
        if not self.usable:
            return R.flight_inputs(sc)
        if self.shared is None:
            inp = R.flight_inputs(sc)
            (K, _, _, PAD, FL, CREW, TERR), _ = inp
            self.shared = (K, PAD, FL, CREW, TERR)  # the first run is flight_inputs' own
            return inp
        K, PAD, FL, CREW, TERR = self.shared
        P = R.plant_params(sc)
        RDR = R.radar_params(sc)
        if self.state:
            R0, V0, S, TLAND = R.initial_state(sc)
        else:
            R0, V0, S, TLAND = FL.R0, FL.V0, FL.S_TLAND, FL.TLAND
        if self.nav:
            dr0, dv0 = R.initial_nav_errors(sc, R0, V0, S)
        else:
            dr0, dv0 = FL.DR0, FL.DV0
        if self.ign:
            TGB, TGA, IGN = R.target_arrays(sc)
            PAD = L.PadLoad(TGB, TGA, IGN, PAD.ABSC, PAD.SLOPE)
        inp = ((K, P, RDR, PAD, L.Start(float(TLAND), S, R0, V0, dr0, dv0, R.imu_errors(sc), FL.DROP), CREW, TERR),
               int((P.T_MAX + 120.0) / P.DT_HIST) + 16)
        if not self.guarded:  # the first run packed here: compared with flight_inputs' packing, bit for bit
            self.guarded = True
            ref = R.flight_inputs(sc)
            if _digest(ref) != _digest(inp):
                self.usable = False
                return ref
        return inp


def _digest(inp) -> bytes:
    """The bytes of a run's flight inputs (every number of every structure, in order)."""
    out = []

    def walk(x):
        if isinstance(x, np.ndarray):
            out.append(str(x.shape).encode() + np.ascontiguousarray(x, dtype=float).tobytes())
        elif isinstance(x, tuple):
            for y in x:
                walk(y)
        else:
            out.append(np.float64(x).tobytes())

    walk(inp)
    return b"".join(out)


def prepare_batch(scenario_raw, scenario_source, spec_raw, seed, run_ids, history_interval):
    """Draw and pack a batch's runs: (noise seeds (n,), drawn {key: column (n,)}, inputs (n,): each run's
    flight inputs or its error text). The draws of all runs are taken at once
    (:func:`apollo_descent.campaign.dispersions.draw_batch`); a run's values are the base scenario's with its
    draws written in, range-checked, and packed by :class:`_Packer`: the same inputs as
    :func:`prepare_runs`, bit for bit. A spec that needs the full scenario build per run goes through
    :func:`prepare_runs`."""
    from .dispersions import draw_batch, noise_seeds
    from .runner import _Worker

    base, spec, nominal = _Worker.get(scenario_raw, scenario_source, spec_raw)
    ids = [int(i) for i in run_ids]
    if not _fast_keys_ok(spec, base) or not ids:
        runs = prepare_runs(scenario_raw, scenario_source, spec_raw, seed, ids, history_interval)
        keys = spec.keys
        drawn = {k: [None if r[2] is None else r[2][k] for r in runs] for k in keys}
        return np.array([r[1] for r in runs], dtype=np.int64), drawn, [r[3] for r in runs]
    noise = noise_seeds(seed, ids)
    drawn = draw_batch(spec, seed, ids, nominal)
    keys = list(drawn)
    # where each drawn number goes (_values_with's work, its parsing done once): the touched sections and
    # vectors are copied per run, the other sections are the base's own tables (only read)
    where = []
    for key in keys:
        sec, rest = key.split(".", 1)
        where.append((sec, rest[:-3], int(rest[-2])) if rest.endswith("]") else (sec, rest, None))
    sections = sorted({w[0] for w in where} | {"sim"})
    vectors = sorted({(w[0], w[1]) for w in where if w[2] is not None})
    packer = _Packer(base, spec)
    hist = float(history_interval)
    meta = {"name": base.name, "description": base.description, "constants_name": base.constants_name,
            "K": base.K, "source": base.source}
    inputs: list = []
    for j, row in enumerate(zip(*(drawn[k].tolist() for k in keys), strict=True)):
        try:
            values = dict(base.values)
            for sec in sections:
                values[sec] = dict(values[sec])
            for sec, name in vectors:
                values[sec][name] = list(values[sec][name])
            for (sec, name, idx), v in zip(where, row, strict=True):
                if idx is None:
                    values[sec][name] = float(v)
                else:
                    values[sec][name][idx] = float(v)
            values["sim"]["seed"] = int(noise[j])
            values["sim"]["history_interval"] = hist
            _check(values, base.K)
            inputs.append(packer.pack(Scenario(values=values, **meta)))
        except Exception as exc:  # noqa: BLE001 - a failing run is data, the campaign goes on
            inputs.append(f"{type(exc).__name__}: {exc}")
    return noise, drawn, inputs


def _drawn_column(values: list):
    """An ``in.*`` column as the per-run rows hold it: floats, or text for a choice of flags or strings."""
    return [None if v is None else str(v) if isinstance(v, (str, bool)) else float(v) for v in values]


def fly_batch(scenario_raw, scenario_source, spec_raw, seed, run_ids, history_interval, parallel: bool = False,
              timings: dict | None = None, fly_stack=None):
    """Fly a batch of runs of a campaign; returns its rows as a pyarrow Table in run-id order, with the
    columns and values of :func:`apollo_descent.campaign.runner.fly_run`'s rows (an error run has only
    run_id, seed, outcome and error; its other columns are null). ``timings``: a dict that gets the
    seconds of each step ("draw_pack", "fly", "rows", "table"; benchmarks/montecarlo.py). ``fly_stack``:
    what flies a :class:`Stack` instead of :meth:`Stack.fly` (campaign/gpu.py: on a GPU)."""
    import time

    import pyarrow as pa

    from .. import jit

    clock = time.perf_counter
    t0 = clock()
    ids = sorted(int(i) for i in run_ids)
    noise, drawn, inputs = prepare_batch(scenario_raw, scenario_source, spec_raw, seed, ids, history_interval)
    t1 = clock()
    n = len(ids)
    good = np.array([not isinstance(x, str) for x in inputs], dtype=bool)
    ok = np.flatnonzero(good)
    cols: dict = {"run_id": pa.array(ids, pa.int64()), "seed": pa.array(noise, pa.int64())}
    outcome = np.full(n, "error", dtype=object)
    error = np.array([x if isinstance(x, str) else "" for x in inputs], dtype=object)
    result: dict = {}
    t_fly = t_rows = 0.0
    if len(ok):
        for key, vals in drawn.items():
            if isinstance(vals, np.ndarray):
                cols[f"in.{key}"] = pa.array(vals, mask=~good)
            else:
                cols[f"in.{key}"] = pa.array(_drawn_column([v if g else None for v, g in zip(vals, good, strict=True)]))
        jit.before_flight()
        groups: dict = {}
        keys: dict = {}  # shared_key by the identity of the shared structures (a batch's runs share them)
        for k in ok:
            (K, _, _, PAD, FL, CREW, TERR), _ = inputs[k]
            ident = (id(K), id(PAD.ABSC), id(PAD.SLOPE), id(FL.DROP), id(CREW), id(TERR))
            if ident not in keys:
                keys[ident] = shared_key(inputs[k])
            groups.setdefault(keys[ident], []).append(k)
        for ks in groups.values():
            ta = clock()
            stack = Stack([inputs[k] for k in ks])
            _, EV, AL, INFO, COUNTS = stack.fly(parallel) if fly_stack is None else fly_stack(stack)
            tb = clock()
            part = rows_from_arrays(EV, AL, INFO, COUNTS)
            for name, vals in part.items():
                vals = np.asarray(vals, dtype=object if isinstance(vals, list) else None)
                if name not in result:
                    result[name] = np.zeros(n, dtype=vals.dtype) if vals.dtype != object else np.full(n, None)
                result[name][ks] = vals
            t_fly += tb - ta
            t_rows += clock() - tb
        outcome[ok] = result.pop("outcome")[ok]
        result.pop("error")
    t2 = clock()
    cols["outcome"] = pa.array(list(outcome), pa.string())
    cols["error"] = pa.array(list(error), pa.string())
    for name, vals in result.items():
        cols[name] = pa.array(list(vals), pa.string()) if vals.dtype == object else pa.array(vals, mask=~good)
    table = pa.table(cols)
    if timings is not None:
        for k, v in (("draw_pack", t1 - t0), ("fly", t_fly), ("rows", t_rows), ("table", clock() - t2)):
            timings[k] = timings.get(k, 0.0) + v
    return table
