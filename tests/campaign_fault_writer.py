"""A child process for tests/campaign_kills.py: runs one small campaign after another
into BASE/c<k> (keeping two runs' series), each followed by a rerun of one of its runs
into BASE/r<k>, until killed. Prints ``campaign k`` or ``rerun k`` as each starts.

Usage: ``python tests/campaign_fault_writer.py BASE START``.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

SPEC = """
[campaign]
samples = 4
seed = 11
plant = "modal"
law = "smooth"
angle_deg = 15.0
chunk = 1
duration = 1.0
[settings]
T1 = 0.35
[dispersions.flexural_rigidity]
kind = "uniform"
relative = 0.2
"""
KEEP = 2


def spec():
    from spaceslew.studies.campaign_spec import spec_from_document

    return spec_from_document(tomllib.loads(SPEC))


def main() -> None:
    from spaceslew.cli import main as cli
    from spaceslew.studies.campaign import run_campaign

    base, k = Path(sys.argv[1]), int(sys.argv[2])
    campaign = spec()
    print("ready", flush=True)
    while True:
        print(f"campaign {k}", flush=True)
        run_campaign(campaign, base / f"c{k}", keep=KEEP, progress=False, notice=lambda _: None)
        print(f"rerun {k}", flush=True)
        argv = ["campaign", "rerun", str(base / f"c{k}"), "--index", str(k % 4)]
        assert cli([*argv, "--out", str(base / f"r{k}")]) == 0
        k += 1


if __name__ == "__main__":
    main()
