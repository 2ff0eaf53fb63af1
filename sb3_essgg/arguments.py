"""``argparse`` types for the numeric arguments of the command lines.

``p.add_argument("--rho", type=number(float, low=0))`` refuses what :func:`float` would let
through and what makes no sense for the argument (``nan``, ``inf``, a negative step cost) as an
argparse error: one line naming the argument, the value and the expected range, exit status 2,
before any work starts. :func:`checked` is the same check for a number given from Python (a
wrapper's or a config's argument): a ValueError naming the argument.
"""

from __future__ import annotations

import argparse
import math
import numbers
from collections.abc import Callable

Number = int | float


def _range(kind: type, low: Number | None, high: Number | None, low_open: bool,
           high_open: bool) -> str:
    noun = "an integer" if kind is int else "a finite number"
    if low is not None and high is not None:
        return (f"{noun} in {'(' if low_open else '['}{low}, {high}"
                f"{')' if high_open else ']'}")
    if low is not None:
        return f"{noun} {'>' if low_open else '≥'} {low}"
    if high is not None:
        return f"{noun} {'<' if high_open else '≤'} {high}"
    return noun


def _within(value: Number, low: Number | None, high: Number | None, low_open: bool,
            high_open: bool) -> bool:
    """Whether ``value`` is finite and within the bounds (see :func:`number`)."""
    return math.isfinite(value) and not (
        (low is not None and (value <= low if low_open else value < low))
        or (high is not None and (value >= high if high_open else value > high)))


def number(kind: type = float, low: Number | None = None, high: Number | None = None,
           low_open: bool = False, high_open: bool = False) -> Callable[[str], Number]:
    """An argparse ``type``: the text as ``kind`` (``int`` or ``float``), finite and within
    ``[low, high]`` (``low_open`` / ``high_open``: the bound itself excluded; ``None``: no
    bound), else :class:`argparse.ArgumentTypeError` saying what was expected."""
    expected = _range(kind, low, high, low_open, high_open)

    def parse(text: str) -> Number:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}") from None
        if not _within(value, low, high, low_open, high_open):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
        return value

    parse.__name__ = kind.__name__  # argparse names the type in some messages
    return parse


#: Counts (episodes, steps, windows): integers ≥ 1; seeds and ids: integers ≥ 0.
count = number(int, low=1)
index = number(int, low=0)


def checked(name: str, value: object, kind: type = float, low: Number | None = None,
            high: Number | None = None, low_open: bool = False, high_open: bool = False
            ) -> Number:
    """``value`` as ``kind`` if it is a finite real number (not a bool, not a string such as
    ``'0.01'``; for ``int`` a whole number) within the bounds of :func:`number`, else a
    ValueError "name=value: expected …" naming the argument and the range."""
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not _within(value, low, high, low_open, high_open)
            or (kind is int and value != int(value))):
        raise ValueError(f"{name}={value!r}: expected "
                         f"{_range(kind, low, high, low_open, high_open)}")
    return kind(value)
