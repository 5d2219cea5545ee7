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
        if not builtins:
            raise InputError(f"{what}: {name_or_path!r} is not an existing file")
        raise InputError(f"{what}: {name_or_path!r} is neither a {kind} ({', '.join(sorted(builtins))}) "
                         "nor an existing file")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8")), str(p)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{what}: {p} is not valid TOML: {e}") from None
    except UnicodeDecodeError:
        raise InputError(f"{what}: {p} is not a text file (TOML must be UTF-8 text)") from None
    except OSError as e:
        raise InputError(f"{what}: cannot read {p}: {e.strerror}") from None


def convert(where: str, value, kind: str):
    """One value of an input table, checked and converted to SI; ``where`` names it in errors
    (``braking.TBRF``, ``disperse[0].sigma``).

    ``kind``: ``"float"`` (a plain number), ``"int"`` (a non-negative integer), ``"bool"``,
    ``"str"``, ``"percent"`` (a number in percent, or a string such as ``"57 %"``), or a dimension
    of :func:`apollo_descent.units.parse_quantity` (``"length"``, ``"time"``, ...: a number in SI or
    a string with units). Numbers must be finite. Raises :class:`InputError` (one line).
    """
    import math

    from .units import parse_quantity

    if kind == "str":
        if not isinstance(value, str):
            raise InputError(f"{where}: {value!r} is not a string")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise InputError(f"{where}: {value!r} is not true or false")
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise InputError(f"{where}: {value!r} is not a non-negative integer")
        return value
    if kind == "float" or (kind == "percent" and not isinstance(value, str)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where}: {value!r} is not a number")
        v = float(value)
    else:
        try:
            v = parse_quantity(value, "fraction" if kind == "percent" else kind)
        except ValueError as e:
            raise InputError(f"{where}: {e}") from None
        if kind == "percent":
            v *= 100.0
    if not math.isfinite(v):
        raise InputError(f"{where}: {value!r} is not a finite number")
    return v


def parse_table(tbl, fields: dict, where: str, names: dict | None = None, allowed: dict | None = None) -> dict:
    """Check and convert a whole input table: ``fields`` maps each allowed key to its kind (see
    :func:`convert`); unknown keys and a non-table are one-line errors naming ``where``. Returns
    {names.get(key, key): value} for the keys present. ``allowed``: key -> what the field allows,
    added to its errors."""
    if not isinstance(tbl, dict):
        raise InputError(f"{where}: {tbl!r} is not a table; allowed keys: {', '.join(fields)}")
    out = {}
    for key, value in tbl.items():
        if key not in fields:
            raise InputError(f"{where}.{key}: unknown field; allowed: {', '.join(fields)}")
        try:
            out[(names or {}).get(key, key)] = convert(f"{where}.{key}", value, fields[key])
        except InputError as e:
            if not allowed or key not in allowed:
                raise
            raise InputError(f"{e}; allowed: {allowed[key]}") from None
    return out


def check_output_dir(path, force: bool, option: str = "--out"):
    """The output directory ``path`` (a Path), refused with a one-line error naming ``option`` if it
    exists as a file, or holds files and ``force`` is not given. Nothing is created."""
    if path is None:
        return None
    d = Path(path)
    if d.exists():
        if not d.is_dir():
            raise InputError(f"{option}: {str(path)!r} exists and is not a directory; give a new or empty directory")
        if not force and any(d.iterdir()):
            raise InputError(
                f"{option}: directory {str(path)!r} is not empty; give a new or empty directory, or add --force "
                f"to write into it (files of the same names are replaced, others are kept)"
            )
    return d
