"""Tables for people: the one formatter behind every table spaceslew prints or writes.

``format_table(head, rows)`` aligns text columns (the first ``left`` columns to the left,
the others, numbers, to the right) under a dashed rule; ``markdown=True`` gives a pipe
table instead (``report.md``). Cells are strings already formatted by the caller
(:func:`spaceslew.sim.results.format_metric` writes ``never`` for a run that never
settled); each column title carries its unit, e.g. ``settle (s)``.
"""

from __future__ import annotations

from collections.abc import Sequence

from spaceslew.errors import ParameterError

__all__ = ["format_table"]


def format_table(
    head: Sequence[str],
    rows: Sequence[Sequence[str]],
    left: int = 1,
    markdown: bool = False,
) -> str:
    """``rows`` under ``head`` as aligned text (or a markdown table), no trailing newline.

    Raises:
        ParameterError: a row whose length differs from the head's.
    """
    bad = [i for i, row in enumerate(rows) if len(row) != len(head)]
    if bad:
        raise ParameterError(f"table rows {bad} do not have the head's {len(head)} cells")
    table = [list(head), *(list(row) for row in rows)]
    if markdown:
        lines = ["| " + " | ".join(row) + " |" for row in table]
        lines.insert(1, "|" + "---|" * len(head))
        return "\n".join(lines)
    widths = [max(len(row[i]) for row in table) for i in range(len(head))]
    lines = [_aligned(row, widths, left) for row in table]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _aligned(cells: Sequence[str], widths: Sequence[int], left: int) -> str:
    padded = [
        cell.ljust(width) if i < left else cell.rjust(width)
        for i, (cell, width) in enumerate(zip(cells, widths, strict=True))
    ]
    return "  ".join(padded).rstrip()
