"""The cold compile in parallel lanes (jit_lanes.py; issue 15's cold compile): the plan is current,
the lanes' code flies the same descent, a stale plan entry only costs time, numba's cache saves
from several processes do not clobber each other, and the dealing of units onto lanes."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from apollo_descent import jit_lanes
from apollo_descent.errors import InputError
from apollo_descent.jit import NOJIT

SRC = str(Path(__file__).resolve().parents[1] / "src")

_FLY = r"""
import hashlib, json, sys
from apollo_descent import jit_lanes
from apollo_descent.sim import run
from apollo_descent.sim.scenario import load_scenario
plan = jit_lanes.load_plan()
bad = next(n for n in plan if n["name"].endswith(":crew_triggers"))
kepler = next(n for n in plan if n["name"].endswith(":kepler_rv"))
bad["types"] = kepler["types"]  # a stale entry: another kernel's argument types
report = jit_lanes.compile_loop(lanes=2, plan=plan)
r = run.fly_scenario(load_scenario("apollo11"))
h = hashlib.sha256()
for k in sorted(r.history_arrays):
    h.update(k.encode()); h.update(r.history_arrays[k].tobytes())
print(json.dumps({"report": report, "history": h.hexdigest(), "summary": r.summary}))
"""


def _history_digest(result) -> str:
    h = hashlib.sha256()
    for k in sorted(result.history_arrays):
        h.update(k.encode())
        h.update(result.history_arrays[k].tobytes())
    return h.hexdigest()


@pytest.mark.slow
@pytest.mark.skipif(NOJIT, reason="plain Python compiles nothing")
def test_lanes_compile_the_loop_that_flies_the_same_descent(tmp_path):
    """A cold compile in two lanes with one entry of the package's plan made stale: every other
    kernel comes from the lanes (the plan is current), the stale one is compiled by the final
    compile instead, and the flight is bit for bit the one of this suite's compiled loop."""
    env = {**os.environ, "PYTHONPATH": SRC, "APOLLO_DESCENT_CACHE": str(tmp_path)}
    for k in ("NUMBA_CACHE_DIR", "APOLLO_DESCENT_NOJIT", "APOLLO_DESCENT_JIT", jit_lanes.LANES_ENV):
        env.pop(k, None)
    out = subprocess.run([sys.executable, "-c", _FLY], capture_output=True, text=True, env=env, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    rep = got["report"]
    assert rep["lanes"] == 2 and rep["units"] >= 20
    assert rep["root_error"] is None and rep["unplanned"] == []
    assert rep["stale"] == ["apollo_descent.sim.loop:crew_triggers"], rep["stale"]
    (failure,) = rep["lane_failures"]
    assert "crew_triggers failed" in failure
    assert sorted(rep["compiled_here"]) == sorted(["apollo_descent.sim.loop:fly_kernel", *rep["split"],
                                                   "apollo_descent.sim.loop:crew_triggers"])
    saved = list(tmp_path.rglob(jit_lanes.REPORT))
    assert len(saved) == 1 and json.loads(saved[0].read_text()) == rep

    from apollo_descent.sim import run
    from apollo_descent.sim.scenario import load_scenario

    here = run.fly_scenario(load_scenario("apollo11"))
    assert got["history"] == _history_digest(here)
    assert got["summary"] == json.loads(json.dumps(here.summary))


def test_the_plan_is_this_numbas_and_names_the_package_kernels():
    plan = jit_lanes.load_plan()
    assert plan, "jit_plan.json missing or written by another numba: python -m apollo_descent.jit_lanes --write-plan"
    names = {n["name"] for n in plan}
    assert jit_lanes.ROOT in names
    assert {"apollo_descent.lgc.servicer:lgc_start", "apollo_descent.sim.loop:servicer_pass",
            "apollo_descent.world.dynamics:truth_substep"} <= names
    if not NOJIT:
        import inspect

        for n in plan:  # each entry names a compiled kernel of the package with that many arguments
            d = jit_lanes._dispatcher(n["name"])
            assert hasattr(d, "compile"), n["name"]
            params = inspect.signature(d.py_func).parameters
            assert len(n["types"]) == len(params), n["name"]


def _tree():
    # root R (own 5) with kids A (10: kids A1 6, A2 3; own 1), B (4), C (3), D (2); and a second
    # top-level compile K (1)
    spec = [("R", None, 29.0, 5.0), ("A", "R", 10.0, 1.0), ("A1", "A", 6.0, 6.0), ("A2", "A", 3.0, 3.0),
            ("B", "R", 4.0, 4.0), ("C", "R", 3.0, 3.0), ("D", "R", 2.0, 2.0), ("K", None, 1.0, 1.0)]
    ids = {name: i for i, (name, *_) in enumerate(spec)}
    nodes = [{"id": i, "name": (jit_lanes.ROOT if name == "R" else f"m:{name}"),
              "parent": ids[parent] if parent else None, "kids": [], "seconds": s, "own": own, "types": []}
             for i, (name, parent, s, own) in enumerate(spec)]
    for n in nodes:
        if n["parent"] is not None:
            nodes[n["parent"]]["kids"].append(n["id"])
    return nodes, ids


def test_units_are_dealt_largest_first_and_split_when_that_is_shorter():
    nodes, ids = _tree()
    dealt, split, span, final = jit_lanes.deal(nodes, 1)
    assert split == [] and final == 5.0 and span == 20.0  # one lane: splitting only lengthens it
    assert [nodes[u]["name"] for u in dealt[0]] == ["m:A", "m:B", "m:C", "m:D", "m:K"]
    dealt, split, span, final = jit_lanes.deal(nodes, 2)
    # A (10) against B+C+D+K (10); split, the lanes would still be 10 long, plus A's own second
    assert split == [] and span == 10.0 and final == 5.0
    dealt, split, span, final = jit_lanes.deal(nodes, 4)
    # four lanes: A alone would be the long pole (10); split, the longest lane is A1 (6), +1 s final
    assert split == [ids["A"]] and span == 6.0 and final == 6.0
    units = sorted(u for lane in dealt for u in lane)
    assert units == sorted(ids[k] for k in ("A1", "A2", "B", "C", "D", "K"))  # each once, none nested
    loads = sorted(sum(nodes[u]["seconds"] for u in lane) for lane in dealt)
    assert loads == [4.0, 4.0, 5.0, 6.0]  # A1 | B | A2+D | C+K: largest first onto the least loaded


def test_lane_count(monkeypatch):
    monkeypatch.setenv(jit_lanes.LANES_ENV, "3")
    assert jit_lanes.lane_count() == 3
    monkeypatch.setenv(jit_lanes.LANES_ENV, "0")
    assert jit_lanes.lane_count() == 0
    assert jit_lanes.compile_loop() is None  # fewer than two lanes: numba's own serial compile
    monkeypatch.delenv(jit_lanes.LANES_ENV)
    assert 1 <= jit_lanes.lane_count() <= jit_lanes.MAX_LANES
    monkeypatch.setenv(jit_lanes.LANES_ENV, "many")
    with pytest.raises(InputError, match=r"^APOLLO_DESCENT_COMPILE_LANES: 'many' is not a whole number"):
        jit_lanes.lane_count()


def test_a_plan_from_another_numba_is_not_used(tmp_path):
    plan = json.loads(jit_lanes.PLAN.read_text())
    plan["numba"] = "0.0.1"
    other = tmp_path / "plan.json"
    other.write_text(json.dumps(plan))
    assert jit_lanes.load_plan(other) is None
    assert jit_lanes.load_plan(tmp_path / "none.json") is None


@pytest.mark.skipif(NOJIT or sys.platform == "win32", reason="the lock is installed with numba, on POSIX")
def test_cache_saves_from_several_savers_keep_every_entry(tmp_path):
    """Two savers of two versions of one function at once, the index write slowed so their windows
    overlap: with jit's lock both entries survive and each loads its own data (numba alone: one
    entry lost, or two keys on one data file)."""
    from numba.core import caching

    import apollo_descent.sim.loop  # noqa: F401  (installs the lock with the kernels)

    assert getattr(caching.IndexDataCacheFile, "_apollo_descent_locked", False)
    saved = []

    class Slow(caching.IndexDataCacheFile):
        def _save_index(self, overloads):
            time.sleep(0.2)
            saved.append(dict(overloads))
            return super()._save_index(overloads)

    def save(key, value):
        Slow(str(tmp_path), "f-1.py311", "stamp").save(key, np.array([value]))

    threads = [threading.Thread(target=save, args=(k, v)) for k, v in (("float64", 1.0), ("int64", 2.0))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    reader = caching.IndexDataCacheFile(str(tmp_path), "f-1.py311", "stamp")
    assert reader.load("float64")[0] == 1.0 and reader.load("int64")[0] == 2.0
    assert len(set(reader._load_index().values())) == 2


@pytest.mark.skipif(NOJIT, reason="plain Python compiles nothing")
def test_no_lanes_where_numbas_cache_saves_are_not_locked(monkeypatch):
    from numba.core import caching

    import apollo_descent.sim.loop  # noqa: F401  (installs the lock with the kernels)

    monkeypatch.setattr(caching.IndexDataCacheFile, "_apollo_descent_locked", False)
    assert jit_lanes.compile_loop(lanes=2) is None  # without fcntl (Windows): numba's serial compile
