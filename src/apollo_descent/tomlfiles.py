"""Reading the package's TOML inputs: a built-in name, a file path, or an already-read table.

Scenarios, targeting constraint sets and dispersion specs all come this way; the one-line errors
name the option, the value and what is allowed.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import InputError


def read_toml(name_or_path, builtins: dict, what: str, kind: str, builtin_source=None) -> tuple[dict, str]:
    """(table, source) of ``name_or_path``: a key of ``builtins`` (name -> resource file), a path, or
    a dict. ``what`` prefixes errors (e.g. "scenario", "--spec"); ``kind`` names the built-ins
    ("built-in scenario"). ``builtin_source(name)`` formats the source of a built-in."""
    if isinstance(name_or_path, dict):
        return name_or_path, "<dict>"
    if name_or_path in builtins:
        src = builtin_source(name_or_path) if builtin_source else f"<built-in {name_or_path}>"
        return tomllib.loads(builtins[name_or_path].read_text(encoding="utf-8")), src
    p = Path(name_or_path)
    if not p.is_file():
        raise InputError(f"{what}: {name_or_path!r} is neither a {kind} ({', '.join(sorted(builtins))}) "
                         "nor an existing file")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8")), str(p)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{what}: {p} is not valid TOML: {e}") from None
    except OSError as e:
        raise InputError(f"{what}: cannot read {p}: {e.strerror}") from None
