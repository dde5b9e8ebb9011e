"""The README's and docs' quoted numbers (scripts/readme_numbers.py): the fast part holds
on a fresh measurement, and the check can fail (an off number, a quote no longer there)."""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import replace
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "readme_numbers.py"


@pytest.fixture(scope="module")
def numbers():
    spec = importlib.util.spec_from_file_location("readme_numbers", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["readme_numbers"] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_a_quote_spreads_over_its_own_rounding(numbers):
    assert numbers.parse_number("3,809") == (3809.0, 0.5)
    assert numbers.parse_number("1.87") == pytest.approx((1.87, 0.005))
    assert numbers.parse_number("3.2e-4") == pytest.approx((3.2e-4, 0.05e-4))
    assert numbers.parse_number("−0.5") == pytest.approx((-0.5, 0.05))


def test_the_check_fails_on_an_off_number_and_on_a_lost_quote(numbers):
    quote = next(q for q in numbers.QUOTES if q.name.startswith("total inertia"))
    assert numbers.check(quote, timings=False)[1]
    off = replace(quote, measure=lambda: 30.7)  # 0.033 off a quote good to 0.0005
    assert not numbers.check(off, timings=False)[1]
    lost = replace(quote, pattern=r"total inertia (?P<value>[0-9.]+) furlongs")
    line, held = numbers.check(lost, timings=False)
    assert not held and line.startswith("MISSING")


def test_the_fast_quotes_hold(numbers, capsys):
    assert numbers.main(["--check", "--fast"]) == 0, capsys.readouterr().out
