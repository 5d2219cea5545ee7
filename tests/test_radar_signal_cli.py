"""The radar-test and radar-sim subcommands (radar_signal/commands.py), on a parser built like the main CLI's."""

from __future__ import annotations

import argparse
import io
import subprocess
import sys

import pytest

from apollo_descent import cli
from apollo_descent.errors import InputError
from apollo_descent.radar_signal import commands


def _parser():
    parser = cli._Parser(prog="apollo-descent")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.add_parsers(sub, cli._Parser)
    return parser


def _run(argv):
    args = _parser().parse_args(argv)
    out, err = io.StringIO(), io.StringIO()
    return commands.run(args, out, err), out.getvalue()


def test_help_texts(capsys):
    for name in commands.COMMANDS:
        with pytest.raises(SystemExit) as stop:
            _parser().parse_args([name, "--help"])
        assert stop.value.code == 0
        text = capsys.readouterr().out
        assert "examples:" in text and "--seed" in text
    with pytest.raises(SystemExit):
        _parser().parse_args(["radar-test", "--help"])
    text = capsys.readouterr().out
    for opt in ("--nonlinearity PCT", "--slope-error PCT", "--drift HZ_PER_S", "--sweeps 1|1000"):
        assert opt in text
    with pytest.raises(SystemExit):
        _parser().parse_args(["radar-sim", "--help"])
    text = capsys.readouterr().out
    for opt in ("--range M", "--velocity VX VY VZ", "--plot DIR", "--force"):
        assert opt in text


def test_radar_test_nominal_passes_and_a_fault_fails():
    status, text = _run(["radar-test"])
    assert status == 0 and "result: PASS" in text
    assert text.count("PASS") == 8 and "INFO" in text  # seven lines with limits + the drift information line
    assert "59.4" in text and "11.88" in text and "99.79" in text
    status, text = _run(["radar-test", "--nonlinearity", "6"])
    assert status == 1 and "result: FAIL" in text
    line = next(ln for ln in text.splitlines() if "mode 1 linearity" in ln)
    assert line.rstrip().endswith("FAIL") and "+5.4" in line
    status, text = _run(["radar-test", "--slope-error", "0.3", "--sweeps", "1", "--seed", "2"])
    assert "most significant digits" in text


@pytest.mark.parametrize("argv, words", [
    (["radar-test", "--nonlinearity", "60"], ["--nonlinearity", "60", "0 to 50"]),
    (["radar-test", "--slope-error", "nan"], ["--slope-error", "nan"]),
    (["radar-test", "--drift", "1e6"], ["--drift", "1e+06", "-10000 to 10000"]),
    (["radar-test", "--sweeps", "10"], ["--sweeps", "10", "1 or 1000"]),
    (["radar-test", "--seed", "-1"], ["--seed", "-1"]),
    (["radar-sim", "--range", "1"], ["--range", "1 m", "3.05 to 12192 m"]),
    (["radar-sim", "--velocity", "-1000", "0", "0"], ["--velocity", "-1000", "capability"]),
])
def test_bad_values_give_one_line_errors(argv, words):
    with pytest.raises(InputError) as exc:
        _run(argv)
    msg = str(exc.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_usage_errors_are_the_main_cli_kind():
    with pytest.raises(cli._UsageError):
        _parser().parse_args(["radar-sim", "--velocity", "1", "2"])
    with pytest.raises(cli._UsageError):
        _parser().parse_args(["radar-test", "--sweeps", "many"])


def test_radar_sim_writes_plots_and_refuses_a_non_empty_directory(tmp_path):
    d = tmp_path / "plots"
    status, text = _run(["radar-sim", "--range", "600", "--velocity", "-40", "3", "25", "--plot", str(d)])
    assert status == 0
    assert "mode 1 (high deviation" in text and "range (Eq 2)" in text and "Vxa (Eq 1)" in text
    names = sorted(p.name for p in d.iterdir())
    assert names == ["sawtooth.png", "spectrum.png", "tracker_error.png"]
    for p in d.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    with pytest.raises(InputError, match="--plot: directory .* is not empty.*--force"):
        _run(["radar-sim", "--plot", str(d)])
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="not a directory"):
        _run(["radar-sim", "--plot", str(tmp_path / "file")])


def test_radar_sim_reports_the_measurement():
    status, text = _run(["radar-sim", "--range", "9000", "--velocity", "-150", "10", "100", "--seed", "1"])
    assert status == 0 and "mode 2 (low deviation" in text
    rng = next(ln for ln in text.splitlines() if "range (Eq 2)" in ln)
    measured = float(rng.split("range (Eq 2)")[1].split()[0])
    assert abs(measured - 9000.0) < 40.0  # counting resolution 19 m per downsweep, 10 downsweeps


def test_parser_class_is_checked():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    with pytest.raises(TypeError):
        commands.add_parsers(sub, cli._Parser)


def test_commands_module_is_light():
    code = ("import sys; import apollo_descent.radar_signal.commands; "
            "print(','.join(m for m in ('numpy', 'numba', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
