"""The mutation check's CI subset: ``tools/mutants.py --fast`` must catch every mutant of its list,
each by the test named for it (see the tool's docstring; the whole list: ``python tools/mutants.py``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_fast_mutants_are_all_caught():
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "mutants.py"), "--fast"], cwd=ROOT,
                       capture_output=True, text=True, timeout=900)
    last = p.stdout.strip().splitlines()[-1] if p.stdout.strip() else ""
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    n, k = last.split(" mutants, ")[0], last.split(" mutants, ")[1].split(" caught")[0]
    assert int(n) >= 5 and n == k, last
