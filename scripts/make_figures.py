"""Make the paper's figures on MuJoCo and copy the PNGs shown in the README to docs/.

    python scripts/make_figures.py [OUT_DIR] [spaceslew figures options...]

Runs ``spaceslew figures --out OUT_DIR`` (default ``figures_out``) with the given
options, then copies ``fig*.png`` to ``docs/figures/``.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from spaceslew.cli import main

DOCS = Path(__file__).resolve().parent.parent / "docs" / "figures"


def make(argv: list[str]) -> int:
    out = Path(argv[0]) if argv and not argv[0].startswith("-") else Path("figures_out")
    options = argv[1:] if argv and not argv[0].startswith("-") else argv
    status = main(["figures", "--out", str(out), *options])
    if status == 0:
        DOCS.mkdir(parents=True, exist_ok=True)
        for png in sorted(out.glob("fig*.png")):
            shutil.copyfile(png, DOCS / png.name)
    return status


if __name__ == "__main__":
    sys.exit(make(sys.argv[1:]))
