"""Architecture rules of DESIGN.md that a test can enforce."""

from __future__ import annotations

import ast
import pathlib

import apollo_descent

PKG = pathlib.Path(apollo_descent.__file__).parent


def _imports(path: pathlib.Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:  # relative: resolve against the file's package
                parts = path.relative_to(PKG.parent).with_suffix("").parts[:-node.level]
                mod = ".".join(parts + ((mod,) if mod else ()))
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
    return found


def test_onboard_code_never_imports_truth():
    """lgc/ and ground/ see navigated state and sensor readings only, never the world."""
    offenders = []
    for sub in ("lgc", "ground"):
        for f in (PKG / sub).rglob("*.py"):
            bad = [m for m in _imports(f) if m.startswith("apollo_descent.world") or m == "world"]
            if bad:
                offenders.append((f.name, bad))
    assert offenders == []
    # and the test does see relative imports (sanity check on a file that has them)
    assert "apollo_descent.world.engine" in _imports(PKG / "sim" / "loop.py") or any(
        m.startswith("apollo_descent.world") for m in _imports(PKG / "sim" / "loop.py"))


def test_package_init_is_light():
    import subprocess
    import sys

    code = ("import sys, apollo_descent; "
            "print(','.join(m for m in ('numba', 'pandas', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_command_line_is_the_outer_wing():
    """Nothing in the package imports the command line; ground/ imports none of sim, api, cli,
    world (the simulator is handed in); crew/ imports neither sim nor the command line; the
    command line itself reaches the package through api (plus the leaf modules errors and units,
    the study grid constants and the radar-signal commands it registers)."""

    def pkg_imports(path):
        return {m for m in _imports(path) if m.startswith("apollo_descent")}

    def under(mod, *names):
        return any(mod == f"apollo_descent.{n}" or mod.startswith(f"apollo_descent.{n}.") for n in names)

    offenders = []
    for f in PKG.rglob("*.py"):
        rel = f.relative_to(PKG).parts
        mods = pkg_imports(f)
        if rel[0] != "cli" and any(under(m, "cli") for m in mods):
            offenders.append((str(f.relative_to(PKG)), "imports the command line"))
        if rel[0] == "ground" and any(under(m, "sim", "api", "cli", "world") for m in mods):
            offenders.append((str(f.relative_to(PKG)),
                              sorted(m for m in mods if under(m, "sim", "api", "cli", "world"))))
        if rel[0] == "crew" and any(under(m, "sim", "cli") for m in mods):
            offenders.append((str(f.relative_to(PKG)), sorted(m for m in mods if under(m, "sim", "cli"))))
        if rel[0] == "cli":
            allowed = ("api", "cli", "errors", "units", "tomlfiles", "study.defaults", "radar_signal.commands")
            bad = sorted(m for m in mods if m != "apollo_descent" and not under(m, *allowed)
                         and m not in ("apollo_descent.__version__",))
            if bad:
                offenders.append((str(f.relative_to(PKG)), bad))
    assert offenders == []
    # the check sees relative imports in the wing (fly.py has 'from ..errors import InputError')
    assert "apollo_descent.errors" in pkg_imports(PKG / "cli" / "fly.py")
