"""Golden regression: the apollo11, r695 and three dispersed flights against tests/golden/*.json.

Tolerances (tools/golden.py): strict on the platform that wrote the files (bit-identity is expected
there: 1e-6 m, 1e-6 m/s, 1e-6 kg, 1e-6 %, 1e-6 deg, 1e-9 s), otherwise 3x the closed loop's measured
numerical noise. A failure prints the difference table; if the change is intended, review it with
``python tools/golden.py --check`` and rewrite the files with ``python tools/golden.py --regen``.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("golden_tool", ROOT / "tools" / "golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)


@pytest.mark.parametrize("case", golden.CASES)
def test_flight_matches_its_golden_file(case):
    p = golden.path_of(case)
    assert p.exists(), f"no golden file {p}; run python tools/golden.py --regen"
    old = json.loads(p.read_text())
    strict = old.get("platform") == golden.platform_fingerprint()
    diffs = golden.compare(old, golden.record(case), strict)
    assert not diffs, "\n" + golden.table(case, diffs) + "\n(python tools/golden.py --check / --regen)"


def test_compare_sees_a_real_change():
    """The comparison itself: a 1 cm altitude change, a renamed event and a 1 ms event shift are
    differences on the strict tier; 3x the envelope is tolerated off-platform."""
    old = json.loads(golden.path_of("r695").read_text())
    new = json.loads(json.dumps(old))
    new["history"]["altitude_m"][5] += 0.01
    new["events"][3]["t"] += 1e-3
    assert {d[0].split(" ")[0] for d in golden.compare(old, new, True)} == {"event", "history.altitude_m"}
    new2 = json.loads(json.dumps(old))
    new2["events"][2]["name"] = "something_else"
    assert any(d[0] == "event sequence" for d in golden.compare(old, new2, True))
    assert old["envelope"]["miss_distance_m"] > 1e-3  # the noise moves the touchdown point (measured)
    new3 = json.loads(json.dumps(old))
    new3["touchdown"]["miss_distance_m"] += 2.0 * old["envelope"]["miss_distance_m"]
    assert golden.compare(old, new3, False) == []
    assert golden.compare(old, new3, True) != []
