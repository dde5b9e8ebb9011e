"""``spaceslew campaign``: a Monte Carlo campaign of batched closed-loop slews.

``spaceslew campaign SPEC.toml --out DIR`` runs every law of the spec on ``samples``
dispersed spacecraft (the TOML format: :mod:`spaceslew.studies.campaign_spec`), in
chunks of batched runs, and writes DIR/runs.parquet (one row per run), DIR/campaign.json
and DIR/figures/. Run again with the same DIR to finish a campaign that was stopped.
``spaceslew campaign rerun DIR --index I --out RUNDIR`` re-runs run I alone on the
single-run path and writes its result.npz, summary.json, replay.rrd and manifest.json,
replaced whole as a slew's --out is. Options a subcommand would ignore are refused.
Before any run, every corner of the dispersed ranges is checked against the single-run
rules and the campaign's wall time is estimated: above 10 min it is refused unless
--force.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from spaceslew.cli.common import (
    add_command,
    add_json_option,
    add_run_limit_options,
    non_negative_int,
    output_dir,
    positive_float,
    positive_int,
    print_json,
)
from spaceslew.sim.plant_registry import BATCH_PLANTS

PLANTS = BATCH_PLANTS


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
        default=None,
        metavar="K",
        help="keep the full series of the first K runs (default: 0)",
    )
    parser.add_argument(
        "--scheduler-timeout",
        type=positive_float,
        default=None,
        metavar="S",
        help="s a Dask cluster may take to answer, to get a worker, or to get one back "
        "after losing them all, at most 60, --scheduler only (default: 30)",
    )
    parser.add_argument(
        "--verbose",
        action="store_true",
        help="show Dask's own log lines (--scheduler only)",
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
    add_run_limit_options(parser, unstable=False)
    parser.set_defaults(func=run_command)


#: Options of the campaign itself, refused by ``campaign rerun`` (it would ignore them).
CAMPAIGN_ONLY = ("plant", "samples", "chunk", "threads", "scheduler", "keep_series",
                 "scheduler_timeout", "verbose")  # fmt: skip


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.errors import ParameterError

    if args.spec == "rerun":
        _refuse(args, CAMPAIGN_ONLY, "campaign rerun re-runs one run as the campaign flew it")
        if args.directory is None or args.index is None:
            raise ParameterError("campaign rerun needs DIR and --index I")
        if args.law is not None and len(args.law) != 1:
            raise ParameterError(f"campaign rerun flies one law, got --law {' '.join(args.law)}")
        return _rerun(Path(args.directory), args.index, args.out, args.law, args.force)
    if args.directory is not None:
        raise ParameterError(f"unexpected argument {args.directory!r} (rerun only)")
    _refuse(args, ("index",), "--index is for campaign rerun DIR --index I")
    if args.scheduler is None:
        _refuse(args, ("scheduler_timeout", "verbose"), "they set the Dask cluster's")
    else:
        from spaceslew.studies.dask_pool import check_address, check_timeout

        check_address(args.scheduler)
        if args.scheduler_timeout is not None:
            check_timeout(args.scheduler_timeout)
    from spaceslew.io.toml_file import read_toml
    from spaceslew.studies.campaign import run_campaign
    from spaceslew.studies.campaign_spec import spec_from_document

    spec = spec_from_document(read_toml(args.spec, "campaign")).with_overrides(
        plant=args.plant,
        laws=tuple(args.law) if args.law else None,
        samples=args.samples,
        chunk=args.chunk,
        force=args.force or None,
    )
    document = run_campaign(
        spec, args.out, args.scheduler, args.threads, args.keep_series or 0,
        not args.quiet, force=args.force, timeout=args.scheduler_timeout or 30.0,
        verbose=args.verbose,
    )  # fmt: skip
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


def _refuse(args: argparse.Namespace, names: tuple[str, ...], why: str) -> None:
    """Refuse options among ``names`` that were given (the command would ignore them)."""
    from spaceslew.errors import ParameterError

    given = [n for n in names if getattr(args, n, None) not in (None, False)]
    if given:
        flags = ", ".join("--" + n.replace("_", "-") for n in given)
        raise ParameterError(f"{flags} would be ignored here: {why}; drop it")


def _rerun(directory: Path, index: int, out: Path, laws: list[str] | None, force: bool) -> int:
    from spaceslew.cli.slew import RUN_FILES, save_run
    from spaceslew.errors import ParameterError
    from spaceslew.io.run_dir import run_directory
    from spaceslew.sim.simulate import run
    from spaceslew.studies.campaign_rerun import finished_campaign

    spec, duration, seeds = finished_campaign(directory)
    law = laws[0] if laws else spec.laws[0]
    if law not in spec.laws or not index < spec.samples:
        raise ParameterError(
            f"the campaign has laws {list(spec.laws)} and indices 0..{spec.samples - 1}, "
            f"got law {law!r}, index {index}"
        )
    if seeds(law, index) != spec.run_seed(index):
        raise ParameterError(
            f"run {index}'s seed column in {str(directory)!r} is {seeds(law, index)}, but "
            f"campaign.json's seed gives {spec.run_seed(index)}: the files disagree"
        )
    with run_directory(out, RUN_FILES) as staging:
        result = run(spec.scenario(index, law, duration).with_(force=force))
        result.metadata["campaign_index"] = index
        save_run(result, staging, with_replay=True)
    print_json({"index": index, "law": law, **result.metrics()})
    sys.stdout.flush()
    return 0
