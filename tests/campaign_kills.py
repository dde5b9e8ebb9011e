"""The campaign kill trial: SIGKILL tests/campaign_fault_writer.py at random instants,
during its campaigns and its reruns, and check after every kill that no directory is
mixed or lost: each campaign directory is spaceslew's (its manifest lists every file)
and, finished by a restart, has exactly the rows of an uninterrupted campaign; each
rerun directory is absent or one whole run (its manifest lists exactly its files, and
their SHA-256 match)."""

from __future__ import annotations

import hashlib
import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
WRITER = Path(__file__).with_name("campaign_fault_writer.py")


def whole_run(directory: Path) -> bool:
    """Whether ``directory`` is one whole run (or absent)."""
    if not directory.exists():
        return True
    manifest = json.loads((directory / "manifest.json").read_text(encoding="utf-8"))
    on_disk = {p.name for p in directory.iterdir()} - {"manifest.json"}
    if on_disk != set(manifest["files"]):
        return False
    return all(
        hashlib.sha256((directory / n).read_bytes()).hexdigest() == e["sha256"]
        for n, e in manifest["files"].items()
    )


def kill_trial(base: Path, kills: int, seed: int = 20261218) -> Counter:
    """``kills`` random kills; the counts of where they landed and what they left."""
    sys.path.insert(0, str(Path(__file__).parent))
    from campaign_fault_writer import KEEP, spec

    from spaceslew.io.run_dir import check_own_directory
    from spaceslew.studies.campaign import run_campaign

    rng, counts, checked = random.Random(seed), Counter(), set()
    campaign = spec()
    reference_dir = base / "reference"
    run_campaign(campaign, reference_dir, keep=KEEP, progress=False)
    reference = pd.read_parquet(reference_dir / "runs.parquet")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    start = 0
    for _ in range(kills):
        writer = subprocess.Popen(
            [sys.executable, str(WRITER), str(base), str(start)],
            stdout=subprocess.PIPE, text=True, env=env,
        )  # fmt: skip
        assert writer.stdout is not None and writer.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.5, 7.0))
        writer.send_signal(signal.SIGKILL)
        writer.wait()
        phases = writer.stdout.read().split("\n")
        last = [p for p in phases if p][-1] if any(phases) else f"campaign {start}"
        counts[f"killed during {last.split()[0]}"] += 1
        for directory in sorted(base.iterdir()):
            if directory.name in checked or not re.fullmatch(r"[cr]\d+", directory.name):
                continue
            if directory.name.startswith("r"):
                assert whole_run(directory), f"mixed run directory {directory}"
                counts["run directories whole"] += 1
            else:
                check_own_directory(directory, "campaign")  # spaceslew's, not mixed
                run_campaign(campaign, directory, keep=KEEP, progress=False)
                rows = pd.read_parquet(directory / "runs.parquet")
                pd.testing.assert_frame_equal(rows, reference, check_exact=True)
                counts["campaigns finished by a restart, rows equal"] += 1
            checked.add(directory.name)
        start = (
            1 + max(int(d.name[1:]) for d in base.iterdir() if re.fullmatch(r"[cr]\d+", d.name))
            if any(re.fullmatch(r"[cr]\d+", d.name) for d in base.iterdir())
            else start
        )
    return counts
