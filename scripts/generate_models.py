"""Write the canonical MJCF models to models/ (default parameters, default segment counts).

Usage: ``python scripts/generate_models.py [--check]``. With ``--check`` nothing is
written; the exit status is 1 if a checked-in file differs from the builders' output
(tests/test_models_checked_in.py runs the same comparison).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from spaceslew.models.canonical import canonical_xml, same_model_text

MODELS = Path(__file__).resolve().parent.parent / "models"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args()
    stale = []
    for name, text in canonical_xml().items():
        path = MODELS / name
        if args.check:
            if not path.exists() or not same_model_text(path.read_text(encoding="utf-8"), text):
                stale.append(name)
        else:
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    if stale:
        print(f"out of date: {', '.join(stale)} (run scripts/generate_models.py)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
