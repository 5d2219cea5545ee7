"""The README cannot be wrong: its numbers are regenerated from flights and campaigns by
tools/readme_numbers.py and must agree with what README.md quotes (within the flights' noise)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("readme_numbers", ROOT / "tools" / "readme_numbers.py")
rn = importlib.util.module_from_spec(spec)
spec.loader.exec_module(rn)

QUOTED = rn.blocks((ROOT / "README.md").read_text(encoding="utf-8"))
#: blocks flown on the emulated AGC: they need the flown ropes (test data in ../shared/rope, never in the
#: repository); with the ropes there these tests fail, never skip
NEEDS_ROPES = {"computers", "own_programs"}
ROPES = (ROOT / ".." / "shared" / "rope").resolve()


def test_readme_has_the_generated_blocks():
    assert set(QUOTED) == set(rn.GENERATORS)


def test_agree_sees_a_changed_number_and_accepts_noise():
    assert rn.agree("| P64 | 2.33 km, 500 s |", "| P64 | 2.33 km, 500 s |") == []
    assert rn.agree("| P64 | 2.33 km, 500 s |", "| P64 | 2.34 km, 502 s |") == []     # noise: a pass, 0.4 %
    assert rn.agree("| P64 | 2.33 km, 500 s |", "| P64 | 2.60 km, 500 s |") != []     # 11 %: wrong
    assert rn.agree("| P64 | 2.33 km, 500 s |", "| P64 | 2.33 km, 530 s |") != []     # 30 s: wrong
    assert rn.agree("| P66 at 45 m |", "| P65 at 45 m |") != []                       # words differ


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(rn.GENERATORS))
def test_readme_numbers_are_what_the_flights_give(name):
    if name in NEEDS_ROPES and not ROPES.is_dir():
        pytest.skip(f"block {name!r} flies the emulated AGC: the flown ropes are not in {ROPES}")
    bad = rn.agree(QUOTED[name], rn.GENERATORS[name]())
    assert bad == [], f"README block {name!r} is out of date (run tools/readme_numbers.py --write): {bad}"
