"""Every hostile case of tests/campaign_case_table.py (the campaign and rerun
directories, the options, the spec rules over every corner, input files, cost before
work, Dask addresses) gives a correct result or one line with exit 2 that names the
file, key or option and the rule, with the user's files untouched and a restarted
campaign's rows equal to an untouched campaign's."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from campaign_case_table import all_cases, release_locks  # noqa: E402
from campaign_cases import run_case  # noqa: E402

CASES = all_cases()


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("SPACESLEW_CASES_CACHE", str(tmp_path_factory.getbasetemp()))
    yield
    release_locks()


@pytest.mark.parametrize("case", CASES, ids=[f"{c.cls}: {c.name}" for c in CASES])
def test_a_hostile_case_holds(case, tmp_path):
    problem = run_case(case, tmp_path)
    assert problem is None, problem
