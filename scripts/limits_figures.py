"""Draw the limits study's sensitivity and Pareto figures from a saved ``limits.json``.

    spaceslew limits --out runs/limits
    python scripts/limits_figures.py runs/limits/limits.json [OUT_DIR]

Writes ``sensitivity.png`` and ``pareto.png`` into OUT_DIR (default ``docs/figures``, the
ones the README shows), with the same drawing functions as ``spaceslew figures --only
sensitivity pareto`` (which reruns the modal-plant study instead of reading a file).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from spaceslew.io.atomic import staged_file
from spaceslew.viz.figures import PNG_DPI
from spaceslew.viz.limits_plots import plot_pareto, plot_sensitivity

DOCS = Path(__file__).resolve().parent.parent / "docs" / "figures"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("document", help="limits.json written by spaceslew limits --out")
    parser.add_argument("out", nargs="?", default=str(DOCS), help="output directory")
    args = parser.parse_args(argv)
    document = json.loads(Path(args.document).read_text(encoding="utf-8"))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, draw in (("sensitivity", plot_sensitivity), ("pareto", plot_pareto)):
        with staged_file(out / f"{name}.png") as temporary:
            draw(document).savefig(temporary, dpi=PNG_DPI, format="png")
        print(out / f"{name}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
