"""campaign/sensitivity.py on synthetic campaign tables whose dependences are known by construction."""

from __future__ import annotations

import numpy as np
import pandas as pd

from apollo_descent.campaign.sensitivity import (
    input_unit,
    mutual_information,
    notable_runs,
    outcome_breakdown,
    render_readable,
    sensitivity,
)


def _table(n=4000, seed=1):
    rng = np.random.default_rng(seed)
    v = rng.uniform(-1.0, 1.0, n)          # miss = 100 |v|: V-shaped, rank correlation ~ 0
    f = rng.normal(0.0, 1.0, n)            # two different failures at its two ends
    lin = rng.normal(0.0, 1.0, n)          # a weak linear effect on the miss
    null = rng.normal(0.0, 1.0, n)         # no effect at all
    outcome = np.where(f > 1.3, "crashed", np.where(f < -1.3, "out_of_propellant", "landed"))
    miss = 100.0 * np.abs(v) + 3.0 * lin + rng.normal(0.0, 2.0, n)
    return pd.DataFrame({"run_id": np.arange(n), "outcome": outcome, "error": "",
                         "in.site.crossrange": v, "in.vehicle.mass": f, "in.navigation.initial_altitude_error": lin,
                         "in.dps.thrust_scale": null, "miss_distance_m": miss,
                         "propellant_remaining_kg": 500.0 + 10 * rng.normal(size=n), "alarms": ""})


def test_v_shaped_input_ranks_first_and_no_effect_ranks_last():
    df = _table()
    rank = sensitivity(df)
    names = [r["input"] for r in rank]
    # the V-shaped miss and the two-sided failure are the two strong dependences
    assert set(names[:2]) == {"site.crossrange", "vehicle.mass"}
    assert names[-1] == "dps.thrust_scale"
    by = {r["input"]: r for r in rank}
    # the V shape: a large share of the miss's entropy; the two-sided failure: of the outcome's
    assert by["site.crossrange"]["share_miss"] > 0.3
    assert by["vehicle.mass"]["share_outcome"] > 0.3
    # the failure input cancels in a rank correlation with failure (symmetric), not here
    fail = (df["outcome"] != "landed").to_numpy(float)
    rho = np.corrcoef(np.argsort(np.argsort(df["in.vehicle.mass"])), fail)[0, 1]
    assert abs(rho) < 0.1
    assert by["dps.thrust_scale"]["score"] < 0.02
    assert by["site.crossrange"]["unit"] == "m" and by["vehicle.mass"]["unit"] == "kg"


def test_mutual_information_of_independent_and_identical_variables():
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=5000), rng.normal(size=5000)
    assert mutual_information(x, y) < 0.01  # bias corrected: about zero
    # identical: MI = entropy of the binning, log2(bins) bits for equal-count bins
    assert abs(mutual_information(x, x, bins=8) - 3.0) < 0.02
    # a categorical y that is a function of x carries its own entropy (3 equiprobable -> log2 3)
    c = np.digitize(x, np.quantile(x, [1 / 3, 2 / 3])).astype(str)
    assert abs(mutual_information(x, c, bins=12) - np.log2(3)) < 0.03


def test_notable_runs_list_failures_with_standout_inputs_and_replay():
    df = _table(n=600)
    rows = notable_runs(df, "mc/a11")
    failed = [r for r in rows if r["why"].startswith("failed")]
    assert failed and all(r["outcome"] != "landed" for r in failed)
    r0 = failed[0]
    assert r0["replay"] == f"apollo-descent fly --from-campaign mc/a11 --run {r0['run_id']} --out run{r0['run_id']}"
    # a failure comes from |vehicle.mass| > 1.3: it stands out when its |z| is 1.5 or more
    x = df.loc[df.run_id == r0["run_id"], "in.vehicle.mass"].iloc[0]
    z = (x - df["in.vehicle.mass"].mean()) / df["in.vehicle.mass"].std(ddof=0)
    names = [s[0] for s in r0["standout"]]
    assert ("vehicle.mass" in names) == (abs(z) >= 1.5)
    worst = [r for r in rows if r["why"].startswith("largest miss")]
    largest = df[df.outcome == "landed"].sort_values("miss_distance_m").run_id.iloc[-1]
    assert worst and worst[0]["run_id"] == int(largest)
    text = render_readable(df, "mc/a11")
    assert "site.crossrange [m]" in text and "--from-campaign mc/a11" in text


def test_outcome_breakdown_counts():
    df = _table(n=1000)
    b = outcome_breakdown(df)
    assert sum(r["runs"] for r in b) == 1000
    assert b[0]["outcome"] == "landed"
    counts = df["outcome"].value_counts()
    for r in b:
        assert r["runs"] == counts[r["outcome"]]
        lo, hi = r["ci95"]
        assert lo <= r["share"] <= hi


def test_input_units():
    assert input_unit("in.vehicle.mass") == "kg"
    assert input_unit("radar.velocity_bias") == "m/s"
    assert input_unit("nosuch.key") == ""
