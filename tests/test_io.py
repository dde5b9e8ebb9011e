"""Input/output helpers: the table formatter, the TOML writers, the progress counting."""

from __future__ import annotations

import tomllib

import pytest

from spaceslew.errors import ParameterError
from spaceslew.io.settings_file import load_settings, settings_toml
from spaceslew.io.table import format_table
from spaceslew.studies import parallel


def test_text_table_aligns_names_left_and_numbers_right():
    text = format_table(["law", "settle (s)"], [["bang-bang", "4.740"], ["zv", "never"]])
    head, rule, first, second = text.splitlines()
    assert head == "law        settle (s)"
    assert rule == "---------  ----------"
    assert first.endswith("     4.740") and second.startswith("zv ") and second.endswith("never")


def test_markdown_table_and_bad_rows():
    text = format_table(["a", "b (J)"], [["x", "1"]], markdown=True)
    assert text.splitlines() == ["| a | b (J) |", "|---|---|", "| x | 1 |"]
    with pytest.raises(ParameterError, match="head's 2 cells"):
        format_table(["a", "b"], [["only one"]])


def test_settings_file_round_trips_exactly_through_tomli_w(tmp_path):
    settings = {"T1": 0.1 + 0.2, "alpha": 1e-300, "tanh_unit": "deg", "feedforward": True}
    path = tmp_path / "tuned.toml"
    path.write_text(settings_toml("smooth", settings), encoding="utf-8")
    assert tomllib.loads(path.read_text())["settings"]["law"] == "smooth"
    assert load_settings(path, "smooth") == settings
    with pytest.raises(ParameterError, match="cannot be written"):
        settings_toml("smooth", {"T1": None})


class _Bar:
    def __init__(self) -> None:
        self.n, self.postfix = 0, ""

    def update(self, steps: int) -> None:
        self.n += steps

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self.postfix = text


def test_progress_counts_ticks_capped_per_job_and_tops_up_a_job_that_ends_early():
    bar = _Bar()
    counter = parallel._Counter(bar, steps=10, jobs=2, unit="start")
    for _ in range(15):  # a job that ticks more than its budget is capped at it
        counter.put((0, 1))
    assert bar.n == 10
    counter.put((1, 3))
    counter.finish(1, "nelder-mead")  # converged early: the rest of its budget at once
    counter.put((1, 5))  # a late tick of a finished job counts nothing
    counter.finish(0, "nelder-mead")
    assert bar.n == 20 and bar.postfix == "2/2 starts done, last: nelder-mead"


def _ticking_job(n: int) -> int:
    for _ in range(n):
        parallel.tick()
    return n


@pytest.mark.parametrize("workers", [1, 2])
def test_run_parallel_returns_in_order_with_ticking_jobs(workers):
    items = [3, 1, 2]
    out = parallel.run_parallel(items, _ticking_job, workers, progress=False, steps_per_item=3)
    assert out == items and parallel._ticks is None
