"""``apollo-descent optimal``: the flown propellant against the fuel-optimal descent.

``apollo-descent optimal [SCENARIO|FILE] [--terminal p64|touchdown|both] [--sets NAMES] [--nodes N]
[--set KEY=VALUE ...] [--plot DIR] [--force]``

Flies the scenario with perfect navigation (landing radar off), then, for each constraint set of
:data:`apollo_descent.study.optimal.CONSTRAINT_SETS`, computes the fuel-optimal descent between
the same states under the same DPS limits and prints the propellant of both, the difference in kg,
the final times and the solve time, next to R-695's statement that the Apollo guidance and
targeting are within 16 kg of the optimum satisfying the same throttling constraint.

Everything it computes comes through :mod:`apollo_descent.api`. Bad input raises
:class:`~apollo_descent.errors.InputError` (one line, exit status 2 in cli.main); the scenario is
checked before the optional solver is looked for.
"""

from __future__ import annotations

import argparse
import math

from ..errors import InputError
from .common import PROG, api, check_outdir, override

DEFAULT_SCENARIO = "r695"
NAMES = ("optimal",)


def add_parser(subparsers, parser_class=argparse.ArgumentParser):
    """Add the ``optimal`` command to ``subparsers`` (the object ``add_subparsers`` returned);
    ``parser_class`` is the CLI's parser class (one-line errors). Returns the new parser."""
    names = ", ".join(api().optimal_constraint_sets())
    # argparse builds sub-parsers with the class the sub-parsers action holds (the parent's class by
    # default); use parser_class for this one
    saved = getattr(subparsers, "_parser_class", None)
    if parser_class is not None and saved is not None:
        subparsers._parser_class = parser_class
    try:
        p = _make(subparsers, names)
    finally:
        if saved is not None:
            subparsers._parser_class = saved
    return p


def _make(subparsers, names):
    p = subparsers.add_parser(
        "optimal",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="compare the flown propellant with the fuel-optimal descent (lossless convexification)",
        description=(
            "Fly the scenario (perfect navigation), then compute the fuel-optimal powered descent\n"
            "between the same states: from the first instant after throttle-up at which the DPS sits\n"
            "at its maximum-thrust point to the P64 terminus (or touchdown), with the DPS thrust\n"
            "limits, the mass dynamics and the Moon's central gravity field in the rotating frame\n"
            "(linearised about the path and iterated). Each problem is solved by lossless\n"
            "convexification (cvxpy, Clarabel) with the final time found by a golden-section search.\n"
            "Prints, per constraint set, the flown and the optimal propellant and their difference,\n"
            "next to R-695's 16 kg (Yang: Apollo guidance + targeting vs the optimum with the same\n"
            "throttling constraint)."
        ),
        epilog=(
            f"constraint sets: {names}\n"
            "  bounds        11 % <= thrust <= 93 % (forbidden band ignored: a lower bound)\n"
            "  band          thrust in 11-65 % or at the 93 % point (sequential convex approach)\n"
            "  apollo        R-695's throttling constraint: 93 % until the flight's own throttling\n"
            "                window (two minutes at P64), 11-65 % during it\n"
            "  apollo+cones  apollo + thrust within 100 deg of the vertical + 5 deg glide slope\n"
            "A last row solves 'bounds' on a flat Moon with uniform gravity: over the ~440 km of the\n"
            "braking phase that model lacks the centrifugal relief and is not comparable (shown to\n"
            "say so).\n"
            "\n"
            "examples:\n"
            f"  {PROG} optimal                       R-695's descent, to the P64 terminus\n"
            f"  {PROG} optimal apollo11 --terminal both --plot out/opt\n"
            f"  {PROG} optimal --sets apollo --nodes 200\n"
            "\n"
            "Needs the optional extra 'optimal' (cvxpy, clarabel)."
        ),
    )
    p.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO, metavar="SCENARIO|FILE",
                   help=f"built-in scenario or scenario TOML file (default: {DEFAULT_SCENARIO})")
    p.add_argument("--terminal", default="p64", choices=("p64", "touchdown", "both"),
                   help="end state of the comparison: the P64 terminus (default), touchdown, or both")
    p.add_argument("--sets", metavar="NAMES", help=f"comma-separated constraint sets (default: all of {names})")
    p.add_argument("--nodes", type=int, default=150, metavar="N",
                   help="discretisation intervals of each optimal trajectory (default 150)")
    p.add_argument("--set", action="append", type=override, default=[], metavar="KEY=VALUE",
                   help="override a scenario field for the flight (as for fly)")
    p.add_argument("--no-uniform", action="store_true", help="leave out the flat-Moon (uniform gravity) row")
    p.add_argument("--plot", metavar="DIR",
                   help="write trajectory and thrust plots (flown vs optimal, per constraint set) into DIR")
    p.add_argument("--force", action="store_true", help="let --plot write into a directory that holds files")
    return p


def _sets(text):
    CONSTRAINT_SETS = api().optimal_constraint_sets()  # noqa: N806

    if text is None:
        return list(CONSTRAINT_SETS)
    names = [s.strip() for s in text.split(",") if s.strip()]
    allowed = ", ".join(CONSTRAINT_SETS)
    if not names:
        raise InputError(f"--sets: {text!r} names no constraint set; choose from {allowed}")
    bad = [s for s in names if s not in CONSTRAINT_SETS]
    if bad:
        raise InputError(f"--sets: unknown constraint set {bad[0]!r}; choose from {allowed}")
    return list(dict.fromkeys(names))


def _fmt(x, nd):
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{nd}f}"


def render_rows(rows, seg, YANG_GAP_KG: float = 16.0) -> list[str]:  # noqa: N803
    """The text table of one terminal's rows (``YANG_GAP_KG``: R-695's gap, from api.optimal_comparison)."""

    end = "P64 terminus" if seg["terminal_name"] == "p64" else "touchdown"
    lines = [
        f"{end}: from TIG + {seg['initial']['t']:.1f} s (DPS at the maximum-thrust point after the throttle-up "
        f"ramp) to TIG + {seg['terminal']['t']:.1f} s: {seg['tf']:.1f} s flown, "
        f"throttling window {seg['throttle_window_s']:.1f} s",
        f"  flown propellant {seg['propellant_kg']:.1f} kg (mass {seg['initial']['mass_kg']:.1f} -> "
        f"{seg['terminal']['mass_kg']:.1f} kg)",
    ]
    head = ["constraint set", "gravity", "flown kg", "optimal kg", "flown-opt kg", "tf flown s", "tf opt s",
            "solve s", "SOCPs", "miss m", "flown meets the set"]
    table = [head]
    for r in rows:
        meets = "yes" if not r["flown_violations"] else "no: " + "; ".join(r["flown_violations"])
        if r["gravity"] == "uniform":
            meets = "flat Moon: not comparable (no centrifugal relief)"
        table.append([r["constraint_set"], r["gravity"], _fmt(r["flown_kg"], 1), _fmt(r["optimal_kg"], 1),
                      _fmt(r["difference_kg"], 1), _fmt(r["tf_flown_s"], 1), _fmt(r["tf_optimal_s"], 1),
                      _fmt(r["solve_time_s"], 2), str(r["n_socp"]), _fmt(r["terminal_miss_m"], 1), meets])
    widths = [max(len(row[i]) for row in table) for i in range(len(head) - 1)]
    for row in table:
        cells = [c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(row[:-1], widths, strict=True))]
        lines.append("  " + "  ".join(cells) + "  " + row[-1])
    for r in rows:
        if r.get("lower_bound_kg") is not None:
            lines.append(f"  {r['constraint_set']}: the sequential answer is within "
                         f"{r['optimal_kg'] - r['lower_bound_kg']:.2f} kg of its lower bound (the band relaxed)")
        if r["relaxation_gap"] > 1e-3:
            lines.append(f"  {r['constraint_set']} ({r['gravity']}): the convex relaxation left up to "
                         f"{100 * r['relaxation_gap']:.1f} % of the maximum thrust unused at some node "
                         "(direction chattering); its propellant still counts that thrust")
    ap = [r for r in rows if r["constraint_set"] == "apollo" and r["gravity"] == "central"]
    if ap:
        what = ("the braking phase, as in the report" if seg["terminal_name"] == "p64" else
                "to touchdown: includes the P64/P66 approach, which the 16 kg is not about")
        lines.append(f"  R-695 (after Yang): Apollo guidance and targeting within {YANG_GAP_KG:g} kg of the optimum "
                     f"with the same throttling constraint; here flown - optimal = {ap[0]['difference_kg']:.1f} kg "
                     f"({what})")
    return lines


def run(args, out, err) -> int:
    """Run ``apollo-descent optimal`` with parsed ``args``; text on ``out``, progress on ``err``."""
    from .. import __version__

    sets = _sets(args.sets)
    if not (isinstance(args.nodes, int) and 20 <= args.nodes <= 1000):
        raise InputError(f"--nodes: {args.nodes!r} is not allowed; give an integer from 20 to 1000")
    plot_dir = check_outdir(args.plot, args.force, "--plot")
    terminals = ["p64", "touchdown"] if args.terminal == "both" else [args.terminal]
    a = api()
    overrides = list(args.set or []) + ["radar.enabled=false"]
    scenario = a.load_scenario(args.scenario, overrides)  # bad input first, then the optional solver
    a.check_optimal_available()  # a missing optional dependency is reported before flying
    print(f"{PROG}: flying {scenario.name} (perfect navigation)...", file=err, flush=True)
    result = a.fly(scenario)
    out.write(f"{PROG} {__version__}: fuel-optimal descent vs the flown {scenario.name} descent "
              f"(perfect navigation; outcome {result.outcome}, {result.propellant_used_kg:.0f} kg ignition to "
              "touchdown)\n")
    out.write("optimum: lossless convexification (cvxpy + Clarabel), free final time by golden section; central\n"
              "gravity linearised about the path and iterated, Moon-fixed rotating frame; same initial and terminal\n"
              "states (position, velocity) and the same DPS thrust limits as the flight\n")
    all_rows = []
    for term in terminals:
        def progress(row, term=term):
            print(f"{PROG}: {term} {row['constraint_set']} ({row['gravity']}): {row['optimal_kg']:.1f} kg in "
                  f"{row['solve_time_s']:.2f} s", file=err, flush=True)

        cmp = a.optimal_comparison(result, scenario, term, sets, nodes=args.nodes,
                                   include_uniform=not args.no_uniform, progress=progress)
        out.write("\n" + "\n".join(render_rows(cmp["rows"], cmp["segment"], cmp["yang_gap_kg"])) + "\n")
        all_rows += cmp["rows"]
    if plot_dir is not None:
        files = a.optimal_plots(all_rows, plot_dir)
        out.write(f"\nfiles: {len(files)} plots written to {plot_dir} ({', '.join(f.name for f in files)})\n")
    out.flush()
    return 0


__all__ = ["add_parser", "render_rows", "run"]
