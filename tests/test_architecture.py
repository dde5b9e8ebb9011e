"""The layer picture in docs/architecture.md is the package's import graph.

The doc's table (between the ``layer-imports`` markers) lists, for each layer, the
layers it imports; grimp builds the graph from the source and the two must be equal,
so the picture cannot drift from the code. The layer rules themselves are import-linter
contracts (``pyproject.toml``), checked in CI by ``lint-imports``.
"""

from __future__ import annotations

import re
from pathlib import Path

import grimp

DOC = Path(__file__).resolve().parent.parent / "docs" / "architecture.md"
#: Package-private helpers every layer may use; not layers.
NOT_LAYERS = {"spaceslew", "spaceslew._exports", "spaceslew.__main__"}


def _documented() -> dict[str, set[str]]:
    text = DOC.read_text(encoding="utf-8")
    table = re.search(r"<!-- layer-imports: begin -->(.*)<!-- layer-imports: end -->", text, re.S)
    assert table, "docs/architecture.md lost its layer-imports table"
    rows = {}
    for line in table.group(1).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 2 and cells[0] not in ("layer", "---"):
            rows[cells[0]] = {c.strip() for c in cells[1].split(",") if c.strip()}
    return rows


def _layer(module: str) -> str | None:
    if module in NOT_LAYERS or not module.startswith("spaceslew."):
        return None
    return module.split(".")[1].removesuffix(".py")


def _measured() -> dict[str, set[str]]:
    graph = grimp.build_graph("spaceslew")
    edges: dict[str, set[str]] = {}
    for module in graph.modules:
        source = _layer(module)
        if source is None:
            continue
        edges.setdefault(source, set())
        for imported in graph.find_modules_directly_imported_by(module):
            target = _layer(imported)
            if target is not None and target != source:
                edges[source].add(target)
    return edges


def test_documented_layer_imports_are_the_import_graph():
    assert _documented() == _measured()
