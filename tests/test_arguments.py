"""Numeric command-line arguments (the experiments' commands, the tuning flags of train.py and
the tuning report): NaN, infinity, negatives, zero and text are argparse errors (one line naming
the argument, the value and the range, exit status 2) before any work."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from sb3_essgg.arguments import count, index, number
from sb3_essgg.experiments import ablation, optimal_length, report, training_curve
from sb3_essgg.experiments.optimal_length import best_lengths
from sb3_essgg.tuning import report as tuning_report
from sb3_essgg.tuning.options import split_tuning_argv


def test_number_refuses_what_float_lets_through():
    rho = number(float, low=0)
    assert rho("0") == 0.0 and rho("0.014") == 0.014
    for text in ("nan", "inf", "-inf", "-0.1", "x", ""):
        with pytest.raises(argparse.ArgumentTypeError,
                           match=rf"^{text!r}: expected a finite number ≥ 0$"):
            rho(text)
    with pytest.raises(argparse.ArgumentTypeError, match=r"expected a finite number > 0$"):
        number(float, low=0, low_open=True)("0")
    with pytest.raises(argparse.ArgumentTypeError, match=r"expected a finite number in \[0, 1\)"):
        number(float, low=0, high=1, high_open=True)("1")
    assert count("3") == 3 and index("0") == 0
    for text in ("0", "-1", "1.5", "nan"):
        with pytest.raises(argparse.ArgumentTypeError, match="expected an integer ≥ 1"):
            count(text)

ONE, ZERO = "an integer ≥ 1", "an integer ≥ 0"
POSITIVE, FRACTION = "a finite number > 0", "a finite number in [0, 1]"


@pytest.mark.parametrize("main, argv, flag, bad, expected", [
    (optimal_length.main, [], "--rho", "nan", "a finite number ≥ 0"),
    (optimal_length.main, ["--rho", "0.01"], "--rho", "inf", "a finite number ≥ 0"),
    (optimal_length.main, [], "--rho", "-0.5", "a finite number ≥ 0"),
    (optimal_length.main, [], "--episodes", "0", "an integer ≥ 1"),
    (optimal_length.main, [], "--max-steps", "nan", "an integer ≥ 1"),
    (optimal_length.main, [], "--seed", "-1", "an integer ≥ 0"),
    (report.main, ["out"], "--select-max-steps", "nan", "a finite number > 0"),
    (report.main, ["out"], "--select-max-steps", "0", "a finite number > 0"),
    (training_curve.main, ["--algo", "a2c", "--out", "x.png"], "--window", "0",
     "an integer ≥ 1"),
    (training_curve.main, ["--algo", "a2c", "--out", "x.png"], "--exp-id", "-1",
     "an integer ≥ 0"),
    (ablation.main, ["--out", "out"], "--workers", "0", "an integer ≥ 1"),
    *[(split_tuning_argv, ["-optimize"], flag, bad, expected) for flag, bad, expected in (
        ("--seeds-per-trial", "0", ONE), ("--seeds-per-trial", "two", ONE),
        ("--target-steps", "nan", POSITIVE), ("--target-steps", "0", POSITIVE),
        ("--length-window", "inf", POSITIVE), ("--length-window", "-5", POSITIVE),
        ("--length-floor", "1.5", FRACTION), ("--length-floor", "nan", FRACTION),
        ("--objective-evals", "0", ONE), ("--heartbeat-interval", "-60", ONE),
        ("--grace-period", "0", ONE), ("--max-retry", "-1", ZERO), ("--max-retry", "1.5", ZERO))],
    (tuning_report.main, ["--storage", "x.db", "--study-name", "s"], "--top-k", "0",
     "an integer ≥ 1"),
])
def test_bad_numbers_are_one_line_usage_errors_before_any_work(main, argv, flag, bad, expected,
                                                               capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [*argv, flag, bad] if flag not in argv else [*argv, bad]
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].endswith(f"error: argument {flag}: '{bad}': expected {expected}")
    usage = [line for line in err if line.startswith(("usage:", " "))]
    assert len(err) - len(usage) == 1  # argparse's usage, then the one line; no traceback
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_best_lengths_refuses_a_step_cost_that_is_no_finite_number():
    returns, lengths = np.zeros((1, 3)), np.array([2])
    for rho in (float("nan"), float("inf"), -0.1, "0.01", True):
        with pytest.raises(ValueError, match=r"rho .*: expected a finite number ≥ 0"):
            best_lengths(returns, lengths, [rho])
