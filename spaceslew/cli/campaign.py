"""``spaceslew campaign``: a Monte Carlo campaign of batched closed-loop slews.

``spaceslew campaign SPEC.toml --out DIR`` runs every law of the spec on ``samples``
dispersed spacecraft (the TOML format: :mod:`spaceslew.studies.campaign_spec`), in
chunks of batched runs, and writes DIR/runs.parquet (one row per run), DIR/campaign.json
and DIR/figures/. Run again with the same DIR to finish a campaign that was stopped.
``spaceslew campaign rerun DIR --index I --out RUNDIR`` re-runs run I alone on the
single-run path and writes its result.npz, summary.json and replay.rrd.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from spaceslew.cli.common import (
    add_command,
    add_json_option,
    non_negative_int,
    output_dir,
    positive_int,
    print_json,
)

PLANTS = ("modal", "mujoco")


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "campaign", __doc__)
    parser.add_argument(
        "spec",
        metavar="SPEC.toml|rerun",
        help="the campaign file, or the word rerun (required)",
    )
    parser.add_argument(
        "directory",
        nargs="?",
        metavar="DIR",
        help="rerun only: the campaign's directory (required there)",
    )
    parser.add_argument(
        "--out",
        type=output_dir,
        required=True,
        metavar="DIR",
        help="the campaign's directory (rerun: the run's) (required)",
    )
    parser.add_argument(
        "--plant", choices=PLANTS, default=None, help="plant of every run (default: the spec's)"
    )
    parser.add_argument(
        "--law",
        nargs="+",
        default=None,
        help="law(s) to fly: registered names, or a user law module:Class or "
        "path/to/file.py:Class (docs/evaluate.md) (default: the spec's)",
    )
    parser.add_argument(
        "--samples",
        type=positive_int,
        default=None,
        metavar="N",
        help="dispersed spacecraft (default: the spec's)",
    )
    parser.add_argument(
        "--chunk",
        type=positive_int,
        default=None,
        metavar="N",
        help="runs per batch, which bounds memory (default: the spec's)",
    )
    parser.add_argument(
        "--threads",
        type=positive_int,
        default=None,
        metavar="N",
        help="MuJoCo batch threads (default: one per core)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="local|ADDRESS",
        help="run the chunks on a Dask LocalCluster (local) or an existing cluster's "
        "scheduler address (default: in this process)",
    )
    parser.add_argument(
        "--keep-series",
        type=non_negative_int,
        default=0,
        metavar="K",
        help="keep the full series of the first K runs (default: %(default)s)",
    )
    parser.add_argument(
        "--index",
        type=non_negative_int,
        default=None,
        metavar="I",
        help="rerun only: the index of the run to re-run alone (required there; default: none)",
    )
    parser.add_argument(
        "--quiet",
        "--no-progress",
        dest="quiet",
        action="store_true",
        help="no progress bar on stderr (--no-progress is the same flag)",
    )
    add_json_option(parser, "the summary and the table")
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.errors import ParameterError

    if args.spec == "rerun":
        if args.directory is None or args.index is None:
            raise ParameterError("campaign rerun needs DIR and --index I")
        return _rerun(Path(args.directory), args.index, args.out, args.law)
    if args.directory is not None:
        raise ParameterError(f"unexpected argument {args.directory!r} (rerun only)")
    from spaceslew.studies.campaign import run_campaign
    from spaceslew.studies.campaign_spec import load_spec

    spec = load_spec(args.spec).with_overrides(
        plant=args.plant,
        laws=tuple(args.law) if args.law else None,
        samples=args.samples,
        chunk=args.chunk,
    )
    document = run_campaign(
        spec, args.out, args.scheduler, args.threads, args.keep_series, not args.quiet
    )
    import pandas as pd

    from spaceslew.studies.campaign import RUNS_FILE
    from spaceslew.studies.campaign_table import campaign_table

    runs = pd.read_parquet(args.out / RUNS_FILE)
    table, rows = campaign_table(spec, runs, document["duration"])
    summary = {k: document[k] for k in ("samples", "laws", "plant", "wall_time_s", "ok_runs")}
    if args.json:
        print_json(summary | {"table": [row.as_dict() for row in rows]})
    else:
        sys.stdout.write(f"{summary['samples']} samples per law, {summary['plant']} plant, ")
        sys.stdout.write(f"{summary['wall_time_s']:.1f} s; {args.out}\n{table}\n")
    return 0


def _rerun(directory: Path, index: int, out: Path, laws: list[str] | None) -> int:
    from spaceslew.errors import ParameterError
    from spaceslew.sim.results import save_result
    from spaceslew.sim.simulate import run
    from spaceslew.studies.campaign import CAMPAIGN_FILE
    from spaceslew.studies.campaign_spec import spec_from_document
    from spaceslew.viz.replay import REPLAY_FILE, write_replay

    path = directory / CAMPAIGN_FILE
    if not path.is_file():
        raise ParameterError(f"{str(directory)!r} is not a finished campaign (no {CAMPAIGN_FILE})")
    document = json.loads(path.read_text(encoding="utf-8"))
    spec = spec_from_document(document["spec"]).with_overrides(
        plant=document["plant"], laws=tuple(document["laws"]), samples=document["samples"]
    )
    law = laws[0] if laws else spec.laws[0]
    if law not in spec.laws or not index < spec.samples:
        raise ParameterError(
            f"the campaign has laws {list(spec.laws)} and indices 0..{spec.samples - 1}, "
            f"got law {law!r}, index {index}"
        )
    result = run(spec.scenario(index, law, document["duration"]))
    result.metadata["campaign_index"] = index
    save_result(result, out)
    write_replay(result, out / REPLAY_FILE)
    print_json({"index": index, "law": law, **result.metrics()})
    sys.stdout.flush()
    return 0
