"""Rope (fixed memory) and pad-load (erasable) files of the flown LGC programs.

A ``.binsource`` file (the Virtual AGC project's transcription of a rope listing's octal pages)
holds octal words, eight to a line; ``;`` starts a comment, ``BANK=n`` (octal) starts a bank of
1024 words, ``@`` marks an unused word, ``CHECKWORDS=n`` (octal) limits the words summed in the
current bank, and ``PARITY=1`` means every word carries a sixth octal digit, an odd-parity bit
over the 15 data bits. Each bank's 15-bit ones'-complement sum with end-around carry equals
+bank or -bank (the last word, the "bugger word", was chosen so). A rope that fails the check
is refused with a :class:`RopeError` naming the bank.

A pad load is a list of ``LMPAD <octal address> <octal word>`` lines (erasable addresses in the
flat 0-3777 numbering: bank E(n) word w is at n*0400 + w).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import InputError

NBANKS = 0o44          # fixed banks 00-43
BANK_WORDS = 1024
ERASABLE_WORDS = 2048  # banks E0-E7 of 256 words


class RopeError(InputError):
    """A rope or pad-load file the emulator cannot accept (one line, naming file, bank or line)."""


def _add15(a: int, b: int) -> tuple[int, int]:
    """AGC ones'-complement add of two 15-bit words in the 16-bit adder: (15-bit overflow-corrected
    sum, overflow +1/-1/0)."""
    a16 = a | 0o100000 if a & 0o40000 else a
    b16 = b | 0o100000 if b & 0o40000 else b
    s = a16 + b16
    if s > 0o177777:
        s = (s + 1) & 0o177777
    ov = 0
    if (s >> 15) != ((s >> 14) & 1):
        ov = 1 if s & 0o40000 else -1
    return ((s >> 1) & 0o40000) | (s & 0o37777), ov


def bank_sum(words) -> int:
    """A bank's sum as the self-check's ROPECHK/ADSUM forms it: ones'-complement AD of every word,
    an overflow folded back in as +1/-1 (TS overflow skip then AD) -- the end-around carry."""
    s = 0
    for w in words:
        s, ov = _add15(s, int(w))
        if ov:
            s, _ = _add15(s, 1 if ov > 0 else 0o77776)
    return s


def _odd_parity_ok(word: int, parity: int) -> bool:
    return (bin(word).count("1") + parity) % 2 == 1


def parse_binsource(text: str, name: str = "rope") -> np.ndarray:
    """Parse a ``.binsource`` text into the 36 x 1024 fixed memory (int32, flat, bank-major).

    Checks every parity digit and every bank sum; raises :class:`RopeError` otherwise.
    """
    fixed = np.zeros(NBANKS * BANK_WORDS, dtype=np.int32)
    seen = np.zeros(NBANKS, dtype=bool)
    parity = False
    bank = -1
    pos = 0
    checkwords = {}
    used = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        up = line.upper()
        if up.startswith("PARITY="):
            parity = up[7:].strip() == "1"
            continue
        if up.startswith("BANK="):
            try:
                bank = int(up[5:].split(",")[0].strip(), 8)
            except ValueError:
                raise RopeError(f"{name}: line {lineno}: bad bank number {line!r}") from None
            if not 0 <= bank < NBANKS:
                raise RopeError(f"{name}: line {lineno}: bank {bank:o} is outside the rope's banks 00-43")
            if seen[bank]:
                raise RopeError(f"{name}: bank {bank:02o} appears twice")
            seen[bank] = True
            pos = 0
            used[bank] = 0
            continue
        if up.startswith("CHECKWORDS="):
            if bank < 0:
                raise RopeError(f"{name}: line {lineno}: CHECKWORDS before any BANK=")
            try:
                checkwords[bank] = int(up[11:].split(",")[0].strip(), 8)
            except ValueError:
                raise RopeError(f"{name}: line {lineno}: bad CHECKWORDS {line!r}") from None
            continue
        if bank < 0:
            raise RopeError(f"{name}: line {lineno}: words before the first BANK= line")
        for tok in line.split():
            if pos >= BANK_WORDS:
                raise RopeError(f"{name}: bank {bank:02o} has more than 1024 words (line {lineno})")
            if tok == "@":
                pos += 1
                continue
            try:
                v = int(tok, 8)
            except ValueError:
                raise RopeError(f"{name}: bank {bank:02o}, line {lineno}: {tok!r} is not an octal word") from None
            if parity:
                if len(tok) != 6:
                    raise RopeError(f"{name}: bank {bank:02o}, line {lineno}: {tok!r} lacks its parity digit")
                word, p = v >> 3, v & 7
                if p > 1 or not _odd_parity_ok(word, p):
                    raise RopeError(f"{name}: bank {bank:02o} word {pos:04o}: parity digit of {tok} is wrong")
                v = word
            if v > 0o77777:
                raise RopeError(f"{name}: bank {bank:02o}, line {lineno}: {tok!r} is more than 15 bits")
            fixed[bank * BANK_WORDS + pos] = v
            pos += 1
            used[bank] = pos
    missing = [f"{b:02o}" for b in range(NBANKS) if not seen[b]]
    if missing:
        raise RopeError(f"{name}: banks {', '.join(missing)} are missing (a rope has banks 00-43)")
    for b in range(NBANKS):
        n = min(checkwords.get(b, BANK_WORDS), BANK_WORDS)
        s = bank_sum(fixed[b * BANK_WORDS:b * BANK_WORDS + n])
        if s not in (b, 0o77777 ^ b):
            raise RopeError(f"{name}: bank {b:02o} sum is {s:05o}, expected {b:05o} or {0o77777 ^ b:05o}: "
                            "the rope is damaged")
    return fixed


def load_rope(path) -> np.ndarray:
    """Read and check a ``.binsource`` file (see :func:`parse_binsource`)."""
    return parse_binsource(_read(path, "the rope"), str(path))


PADLOAD_LINE = "'LMPAD <octal address 0-3777> <octal word 0-77777>'"


def parse_padload(text: str, name: str = "padload") -> list[tuple[int, int]]:
    """``LMPAD <octal address> <octal word>`` lines (``#``/``;`` comments) -> [(flat erasable
    address, word)], in file order. The one reader of the pad-load format: the emulator's cold start
    and the ground's decoder (``ground/padload.py``) both use it."""
    out = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].split(";", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        try:
            if len(parts) != 3 or parts[0].upper() != "LMPAD":
                raise ValueError
            addr, word = int(parts[1], 8), int(parts[2], 8)
            if not (0 <= addr < ERASABLE_WORDS and 0 <= word <= 0o77777):
                raise ValueError
        except ValueError:
            raise RopeError(f"{name}: line {lineno}: {line!r} is not {PADLOAD_LINE}") from None
        out.append((addr, word))
    return out


def load_padload(path) -> list[tuple[int, int]]:
    """Read and check a pad-load file (see :func:`parse_padload`)."""
    return parse_padload(_read(path, "the pad load"), str(path))


def _read(path, what: str) -> str:
    """The text of a rope or pad-load file, or a one-line RopeError naming it."""
    try:
        return Path(path).read_text(encoding="latin-1")
    except OSError as exc:
        raise RopeError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None


ROPE_NAMES = {"luminary099": "Luminary099.binsource", "luminary116": "Luminary116.binsource",
              "luminary210": "Luminary210.binsource"}


def resolve_rope(name_or_path: str | None) -> Path:
    """The rope file for a path or a name like ``luminary099`` (looked up inside
    ``$APOLLO_DESCENT_ROPE`` when that is a directory). None: ``$APOLLO_DESCENT_ROPE`` itself."""
    env = os.environ.get("APOLLO_DESCENT_ROPE", "")
    if not name_or_path:
        if not env:
            raise RopeError("--rope: no rope given; pass --rope FILE or set APOLLO_DESCENT_ROPE "
                            "(a .binsource file or a directory holding Luminary099.binsource ...)")
        p = Path(env)
        if p.is_dir():
            p = p / ROPE_NAMES["luminary099"]
        return p
    p = Path(name_or_path)
    if p.is_file():
        return p
    key = name_or_path.lower().removesuffix(".binsource")
    if env and Path(env).is_dir():
        for cand in (Path(env) / name_or_path, Path(env) / ROPE_NAMES.get(key, name_or_path + ".binsource")):
            if cand.is_file():
                return cand
    raise RopeError(f"--rope: {name_or_path!r} is not a file"
                    + (f" nor a rope in {env}" if env and Path(env).is_dir() else "")
                    + f"; give a .binsource path or one of {', '.join(ROPE_NAMES)} with APOLLO_DESCENT_ROPE "
                    "set to the folder holding them")
