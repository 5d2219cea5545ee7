"""Which dispersed inputs matter, and which runs to look at: a campaign you can read.

* :func:`sensitivity` ranks the dispersed inputs by **mutual information** (in bits) with the
  run's outcome (a category: landed, hard_landing, crashed, ...) and with the miss distance of the
  runs that came down. Mutual information sees any dependence, not only a monotone one: a miss that
  grows with ``|x|`` (V-shaped) or an input that sends runs into two different failures at its two
  ends both score high, where a rank correlation gives about zero. The estimator is the plug-in
  estimate on equal-count bins of the input (and of the miss), less the Miller-Madow bias
  ``(B_x - 1)(B_y - 1) / (2 N ln 2)`` so that an input without effect scores about zero.
  Each score is also given as a fraction of the outcome's (or the binned miss's) entropy: the share
  of its uncertainty that knowing the input removes.
* :func:`notable_runs` lists the failed runs and the worst landings (largest miss, least
  propellant) with their id, outcome, the inputs that stand out in them (z-score against the whole
  campaign) and the command that flies the run again with its full history and plots.
* :func:`outcome_breakdown` counts the outcomes with their share, 95 % interval and alarms.

All input values are SI; :func:`input_unit` names the unit of a dispersed key.
"""

from __future__ import annotations

import math

import numpy as np

SAFE = ("landed",)
DOWN = ("landed", "hard_landing")

_DIM_UNITS = {"length": "m", "time": "s", "mass": "kg", "force": "N", "speed": "m/s", "acceleration": "m/s²",
              "angle": "rad", "rate": "rad/s", "angular_accel": "rad/s²", "fraction": "fraction",
              "float": "", "int": "", "bool": "", "str": ""}


def input_unit(key: str) -> str:
    """The SI unit of a dispersed scenario key (``vehicle.mass`` -> ``kg``; '' when dimensionless)."""
    key = key[3:] if key.startswith("in.") else key
    try:
        from .dispersions import _dimension

        dim, _ = _dimension(key)
    except Exception:  # noqa: BLE001 - an unknown key just has no unit
        return ""
    return _DIM_UNITS.get(dim, "")


def with_unit(key: str) -> str:
    """``key [unit]``, or the key alone when it has none."""
    u = input_unit(key)
    return f"{key} [{u}]" if u else key


# -- mutual information ------------------------------------------------------------------------


def _codes(x: np.ndarray, bins: int) -> tuple[np.ndarray, int]:
    """Integer bin codes of ``x``: categories as they are, numbers in ``bins`` equal-count bins."""
    if x.dtype.kind in "OUSb":
        _, codes = np.unique(x.astype(str), return_inverse=True)
        return codes.ravel(), int(codes.max()) + 1 if codes.size else 0
    xf = x.astype(float)
    u = np.unique(xf)
    if u.size <= bins:  # few distinct values (a choice): each its own bin
        codes = np.searchsorted(u, xf)
        return codes, int(u.size)
    edges = np.quantile(xf, np.linspace(0.0, 1.0, bins + 1)[1:-1])
    codes = np.searchsorted(edges, xf, side="right")
    _, codes = np.unique(codes, return_inverse=True)  # drop bins left empty by ties
    return codes.ravel(), int(codes.max()) + 1


def _entropy(c: np.ndarray) -> float:
    p = np.bincount(c) / c.size
    p = p[p > 0]
    return float(-(p * np.log2(p)).sum())


def mutual_information(x, y, bins: int | None = None) -> float:
    """Mutual information in bits between ``x`` and ``y`` (numbers are binned in equal-count bins,
    strings and booleans are categories), Miller-Madow bias corrected, never below 0."""
    x, y = np.asarray(x), np.asarray(y)
    n = x.size
    if n < 8:
        return 0.0
    if bins is None:
        bins = int(min(16, max(3, round(n ** (1.0 / 3.0)))))
    cx, bx = _codes(x, bins)
    cy, by = _codes(y, bins)
    if bx < 2 or by < 2:
        return 0.0
    joint = np.bincount(cx * by + cy, minlength=bx * by).reshape(bx, by) / n
    px, py = joint.sum(axis=1), joint.sum(axis=0)
    nz = joint > 0
    mi = float((joint[nz] * np.log2(joint[nz] / np.outer(px, py)[nz])).sum())
    mi -= (bx - 1) * (by - 1) / (2.0 * n * math.log(2.0))
    return max(mi, 0.0)


def sensitivity(df, top: int | None = None) -> list[dict]:
    """The dispersed inputs (``in.*`` columns) ranked by how much they tell about the outcome and
    the miss distance. Each row: ``input``, ``unit``, ``mi_outcome_bits``, ``mi_miss_bits``,
    ``share_outcome`` and ``share_miss`` (fractions of the entropy explained), and ``score``
    (the larger share, the ranking key)."""
    cols = [c for c in df.columns if c.startswith("in.")]
    outcome = np.unique(df["outcome"].astype(str).to_numpy(), return_inverse=True)[1].ravel()  # codes
    h_out = _entropy(outcome) if len(df) else 0.0
    down = df["outcome"].isin(DOWN).to_numpy()
    miss = df["miss_distance_m"].to_numpy(float) if "miss_distance_m" in df else np.full(len(df), np.nan)
    mok = down & np.isfinite(miss)
    n_m = int(mok.sum())
    bins_m = int(min(16, max(3, round(n_m ** (1.0 / 3.0))))) if n_m else 3
    h_miss = _entropy(_codes(miss[mok], bins_m)[0]) if n_m >= 8 else 0.0
    rows = []
    for c in cols:
        x = df[c].to_numpy()
        if x.dtype.kind not in "OUSb":
            x = x.astype(float)
            if not np.isfinite(x).all() or np.std(x) == 0:
                continue
        elif len(set(x.astype(str))) < 2:
            continue
        mi_o = mutual_information(x, outcome) if h_out > 0 else 0.0
        mi_m = mutual_information(x[mok], miss[mok], bins_m) if h_miss > 0 else 0.0
        so = mi_o / h_out if h_out > 0 else 0.0
        sm = mi_m / h_miss if h_miss > 0 else 0.0
        rows.append({"input": c[3:], "unit": input_unit(c), "mi_outcome_bits": mi_o, "mi_miss_bits": mi_m,
                     "share_outcome": so, "share_miss": sm, "score": max(so, sm)})
    rows.sort(key=lambda r: (-r["score"], -(r["share_outcome"] + r["share_miss"]), r["input"]))
    return rows[:top] if top else rows


# -- runs to look at ---------------------------------------------------------------------------


def replay_command(campaign_dir, run_id: int) -> str:
    import shlex

    rid = int(run_id)
    return f"apollo-descent fly --from-campaign {shlex.quote(str(campaign_dir))} --run {rid} --out run{rid}"


def _input_stats(df) -> dict:
    """{column: (values, mean, standard deviation)} of the numeric inputs that vary."""
    stats = {}
    for c in (c for c in df.columns if c.startswith("in.")):
        if df[c].dtype.kind not in "fiu":
            continue
        v = df[c].to_numpy(float)
        sd = float(np.nanstd(v))
        if sd > 0:
            stats[c] = (v, float(np.nanmean(v)), sd)
    return stats


def standout_inputs(df, row_index, k: int = 3, z_min: float = 1.5, stats=None) -> list[tuple[str, float, float, str]]:
    """The (at most ``k``) numeric inputs of one run furthest from the campaign's mean, as
    (input, value, z-score, unit), |z| >= ``z_min``, largest first."""
    stats = _input_stats(df) if stats is None else stats
    out = []
    for c, (v, mean, sd) in stats.items():
        x = float(v[row_index])
        z = (x - mean) / sd
        if abs(z) >= z_min:
            out.append((c[3:], x, float(z), input_unit(c)))
    out.sort(key=lambda r: -abs(r[2]))
    return out[:k]


def notable_runs(df, campaign_dir=".", n_failed: int = 10, n_worst: int = 3) -> list[dict]:
    """Failed runs (outcome not 'landed', first ``n_failed`` by run id) and the worst landings
    (largest miss distance, least propellant remaining: ``n_worst`` of each), each with
    ``run_id``, ``outcome``, ``why`` (what makes it notable), ``standout`` (see
    :func:`standout_inputs`) and ``replay`` (the command to fly it again)."""
    rows, seen = [], set()
    stats = _input_stats(df)

    def add(i, why):
        rid = int(df["run_id"].iloc[i])
        if rid in seen:
            return
        seen.add(rid)
        rows.append({"run_id": rid, "outcome": str(df["outcome"].iloc[i]), "why": why,
                     "standout": standout_inputs(df, i, stats=stats), "replay": replay_command(campaign_dir, rid)})

    failed = np.flatnonzero(~df["outcome"].isin(SAFE).to_numpy())
    for i in failed[:n_failed]:
        err = str(df["error"].iloc[i]) if "error" in df and isinstance(df["error"].iloc[i], str) else ""
        add(i, f"failed: {df['outcome'].iloc[i]}" + (f" ({err[:80]})" if err else ""))
    landed = np.flatnonzero(df["outcome"].isin(SAFE).to_numpy())
    if landed.size:
        miss = df["miss_distance_m"].to_numpy(float)[landed]
        for j in np.argsort(-np.nan_to_num(miss, nan=-1.0))[:n_worst]:
            add(landed[j], f"largest miss: {miss[j]:.1f} m ({miss[j] / 0.3048:.0f} ft)")
        prop = df["propellant_remaining_kg"].to_numpy(float)[landed]
        for j in np.argsort(np.nan_to_num(prop, nan=np.inf))[:n_worst]:
            add(landed[j], f"least propellant: {prop[j]:.0f} kg ({prop[j] / 0.45359237:.0f} lb) remaining")
    return rows


def outcome_breakdown(df) -> list[dict]:
    """One row per outcome: ``outcome``, ``runs``, ``share``, ``ci95`` (Wilson), ``alarms`` (codes
    and the runs that had them), most frequent outcome first."""
    from .summary import wilson

    n = len(df)
    out = []
    for outcome, g in df.groupby("outcome"):
        alarms: dict[str, int] = {}
        for s in g.get("alarms", []):
            for code in (s or "").split(","):
                if code:
                    alarms[code] = alarms.get(code, 0) + 1
        out.append({"outcome": str(outcome), "runs": len(g), "share": len(g) / n if n else math.nan,
                    "ci95": list(wilson(len(g), n)), "alarms": alarms})
    out.sort(key=lambda r: (-r["runs"], r["outcome"]))
    return out


def render_readable(df, campaign_dir=".", top: int = 8) -> str:
    """The text of the breakdown, the sensitivity ranking and the runs to look at."""
    lines = ["outcomes:"]
    for r in outcome_breakdown(df):
        lo, hi = r["ci95"]
        al = ", ".join(f"{k} in {v} runs" for k, v in sorted(r["alarms"].items()))
        lines.append(f"  {r['outcome']:18s} {r['runs']:6d}  {100 * r['share']:5.1f} % "
                     f"(95 % {100 * lo:.1f}-{100 * hi:.1f} %)" + (f"; alarms {al}" if al else ""))
    sens = sensitivity(df, top)
    if sens:
        lines.append("what the outcome and the miss depend on (mutual information, bits; share of the entropy):")
        for r in sens:
            lines.append(f"  {with_unit(r['input']):48s} outcome {r['mi_outcome_bits']:.3f} "
                         f"({100 * r['share_outcome']:4.1f} %)"
                         f"  miss {r['mi_miss_bits']:.3f} ({100 * r['share_miss']:4.1f} %)")
    notable = notable_runs(df, campaign_dir)
    if notable:
        lines.append("runs to look at:")
        for r in notable:
            so = "; ".join(f"{k} = {v:.4g} {u} (z {z:+.1f})".replace("  ", " ") for k, v, z, u in r["standout"])
            lines.append(f"  run {r['run_id']}: {r['why']}" + (f"; stands out: {so}" if so else ""))
            lines.append(f"    {r['replay']}")
    return "\n".join(lines) + "\n"
