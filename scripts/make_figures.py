"""Make the paper's figures on MuJoCo and copy the ones the README shows into docs/.

    python scripts/make_figures.py [OUT_DIR]

Same as ``spaceslew figures --out OUT_DIR`` (default ``figures_out``), then copies
:data:`README_FIGURES` to ``docs/figures/``.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from spaceslew.viz.figures import FigureOptions, make_figures

DOCS = Path(__file__).resolve().parent.parent / "docs" / "figures"
#: The PNGs the README shows (the others stay in OUT_DIR: docs/ is kept small).
README_FIGURES = ("fig3.png", "fig6.png", "fig8.png", "fig8_flexible_only.png")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="figures_out", help="output directory")
    out = Path(parser.parse_args(argv).out)
    report = make_figures(out, FigureOptions(plant="mujoco"))
    DOCS.mkdir(parents=True, exist_ok=True)
    for name in README_FIGURES:
        shutil.copyfile(out / name, DOCS / name)
    print(report.report)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
