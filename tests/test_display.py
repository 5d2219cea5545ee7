"""Result's repr/_repr_html_/plot, api.compare and the report's number formats, on hand-built
flights (no closed loop)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from apollo_descent import api
from apollo_descent.errors import InputError
from apollo_descent.report.style import decimate_indices, si_feet
from test_plots import fake_result


def test_repr_is_readable():
    r = fake_result(p65=True)
    r.propellant_used_kg = np.float64(7123.4)
    r.touchdown = {k: np.float64(v) for k, v in r.touchdown.items()}
    text = repr(r)
    assert "np.float64" not in text and "array(" not in text
    assert text.startswith(f"<Result {r.scenario}: {r.outcome}; propellant used 7123 kg")
    for e in r.events:
        assert e["name"] in text
    assert "-0.0 " not in text


def test_repr_html_escapes_and_tables():
    r = fake_result()
    r.scenario = "<b>x</b>"
    h = r._repr_html_()
    assert "<b>x</b>" not in h and "&lt;b&gt;x&lt;/b&gt;" in h
    assert h.count("<tr>") == len(r.events) + 1


def test_plot_returns_a_figure_of_the_descent():
    r = fake_result(p65=True)
    fig = r.plot()
    assert len(fig.axes) >= 3 and "descent profile" in fig._suptitle.get_text()
    png = fig._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert r.plot("thrust") is not fig
    with pytest.raises(InputError, match="kind 'nosuch'"):
        r.plot("nosuch")


def test_compare_gives_the_differences():
    a = fake_result()
    b = dataclasses.replace(a, events=[dict(e, t=e["t"] + 2.5) for e in a.events],
                            touchdown=dict(a.touchdown, miss_distance_m=a.touchdown["miss_distance_m"] + 10.0))
    d = api.compare(a, b, labels=("one", "two"))
    t = d[d.quantity == "t"]
    assert len(t) == len(a.events) and np.allclose(t["difference"], 2.5)
    miss = d[(d.item == "touchdown") & (d.quantity == "miss_distance_m")].iloc[0]
    assert miss["difference"] == pytest.approx(10.0) and miss["unit"] == "m"
    with pytest.raises(InputError, match="not a Result"):
        api.compare(a, {"outcome": "landed"})


def test_si_feet_formats():
    assert si_feet(1466157.4) == "1\u2009466 km (4\u2009810\u2009228 ft)"
    assert si_feet(7910.4) == "7\u2009910 m (25\u2009953 ft)"
    assert si_feet(13.24) == "13.2 m (43.4 ft)"
    assert si_feet(-0.001) == "0.00 m (0.00 ft)"  # never "-0.00"
    assert si_feet(float("nan")) == "n/a" and si_feet(None) == "n/a"


def test_decimation_keeps_what_must_not_vanish():
    keep = [np.array([3, 5, 7, 9999])]
    idx = decimate_indices(10_000, keep, max_points=100)
    assert idx[0] == 0 and idx[-1] == 9999 and {3, 5, 7} <= set(idx.tolist())
    assert len(idx) <= 110 and np.all(np.diff(idx) > 0)
    assert len(decimate_indices(50, keep, max_points=100)) == 50


def test_interactive_page_is_self_contained_and_escaped():
    from apollo_descent.report.interactive import flight_interactive_html

    r = fake_result(p65=True)
    r.scenario = "x</script><script>alert(1)</script>"
    page = flight_interactive_html(r, {"source": "<i>src</i>"})
    assert "<script>alert" not in page and "</script><script>alert" not in page
    assert "<script src" not in page and "https://" not in page.split("<script>")[0]  # nothing fetched
    assert page.count("<script>") == 2  # plotly.js and the page's own script


def test_figures_drawn_in_workers_equal_those_drawn_here(tmp_path):
    from apollo_descent.report.plots import PLOT_FILES, flight_svgs, render_flight

    r = fake_result(p65=True)
    one = render_flight(r, tmp_path / "one", svg=True, workers=1)
    two = render_flight(r, tmp_path / "two", svg=True, workers=2)
    for name in PLOT_FILES:
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes(), name
        assert one[name].startswith("<svg") and len(two[name]) > 10_000
    # the report takes the SVGs of that drawing (no second drawing)
    assert [s for _, _, s in flight_svgs(r)] == [two[n] for n in PLOT_FILES]
