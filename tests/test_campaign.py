"""Campaigns: the batched modal plant against the single-run path, the spec's checks,
runs.parquet, restart, rerun, and results independent of the chunking and scheduler."""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from threadpoolctl import threadpool_limits

from spaceslew.cli import main
from spaceslew.control.base import Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.batch_loop import METRIC_KEYS, run_batch
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.results import load_result
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.studies.campaign import run_campaign
from spaceslew.studies.campaign_spec import spec_from_document

SPEC = """
[campaign]
samples = 8
seed = 7
plant = "modal"
law = "smooth"
angle_deg = 15.0
duration = 1.5
chunk = 3
[settings]
T1 = 0.35
[dispersions.flexural_rigidity]
kind = "uniform"
relative = 0.2
[dispersions.hub_inertia]
kind = "truncnormal"
relative = 0.05
[dispersions.initial_error]
kind = "truncnormal"
absolute = 0.02
"""


@pytest.fixture(autouse=True)
def _one_blas_thread():
    with threadpool_limits(1):
        yield


def _dispersed(n: int) -> list:
    rng = np.random.default_rng(3)
    return [
        replace(
            DEFAULT_SPACECRAFT,
            flexural_rigidity=20.0 * (1 + 0.2 * rng.uniform(-1, 1)),
            linear_density=1.0 * (1 + 0.1 * rng.uniform(-1, 1)),
        )
        for _ in range(n)
    ]


@pytest.mark.parametrize(
    ("law", "method"), [("smooth", "zoh"), ("smooth", "rk4"), ("zvd", "zoh"), ("smooth-zv", "zoh")]
)
def test_batch_modal_plant_agrees_with_single_runs(law: str, method: str) -> None:
    """8 dispersed runs in one batch: hub angle <= 1e-9 rad, elastic energy <= 1e-9
    relative to its peak, metrics equal, against each run alone on the single-run path."""
    crafts, n, duration = _dispersed(8), 8, 1.5
    e0 = -np.radians(np.linspace(8.0, 20.0, n))
    settings = dict(FIG3_SETTINGS) if law.startswith("smooth") else {}
    plant = BatchModalPlant(crafts, e0, np.zeros(n), 1e-3, method)
    controller = build_batch_controller(law, [DEFAULT_SPACECRAFT] * n, [settings] * n, 1e-3)
    inertia = np.array([c.total_inertia for c in crafts])
    outcome = run_batch(plant, controller, Target(), duration, 5.0, inertia, keep=n)
    for i in range(n):
        scenario = rest_to_rest(
            math.degrees(-e0[i]), plant="modal", law=law, settings=settings,
            spacecraft=crafts[i], design=DEFAULT_SPACECRAFT, duration=duration,
            modal_method=method,
        )  # fmt: skip
        alone = run(scenario)
        assert np.max(np.abs(alone.hub_angle - outcome.series["hub_angle"][:, i])) <= 1e-9
        energy = outcome.series["elastic_energy"][:, i]
        assert np.max(np.abs(alone.elastic_energy - energy)) <= 1e-9 * np.max(energy)
        for key, value in alone.metrics().items():
            batch = outcome.metrics[key][i]
            if value is None:
                assert np.isnan(batch)
            else:
                assert batch == pytest.approx(value, rel=1e-9, abs=1e-12), key
        assert outcome.status[i] == "ok"


def _write(tmp_path: Path, text: str = SPEC) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_campaign_writes_runs_and_rerun_reproduces_a_row(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    command = ["campaign", str(_write(tmp_path)), "--out", str(out), "--keep-series", "2"]
    assert main([*command, "--no-progress"]) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    table = pq.read_table(out / "runs.parquet")
    assert table.num_rows == 8 and list(runs["index"]) == list(range(8))
    expected = {"index", "seed", "status", "law", "flexural_rigidity", "hub_inertia"}
    assert expected | set(METRIC_KEYS) | {"initial_error"} <= set(table.column_names)
    assert (runs["status"] == "ok").all() and runs["seed"].nunique() == 8
    assert runs["flexural_rigidity"].between(16.0, 24.0).all()
    assert (out / "campaign.json").is_file() and (out / "figures" / "pass_fraction.png").is_file()
    kept = sorted((out / "series" / "smooth").iterdir())
    assert [k.name for k in kept] == ["run_000000000", "run_000000001"]
    series = load_result(kept[1])
    assert series.metrics()["max_elastic_energy"] == runs.iloc[1]["max_elastic_energy"]
    capsys.readouterr()
    rerun_dir = tmp_path / "run5"
    assert main(["campaign", "rerun", str(out), "--index", "5", "--out", str(rerun_dir)]) == 0
    alone = run(spec_from_document(_document(tmp_path)).scenario(5, "smooth", 1.5))
    row = runs.iloc[5]
    assert row["flexural_rigidity"] == alone.metadata["spacecraft"]["flexural_rigidity"]
    for key, value in alone.metrics().items():
        assert (
            row[key] == pytest.approx(value, rel=1e-9, abs=1e-12)
            if value is not None
            else (np.isnan(row[key]))
        )
    assert (rerun_dir / "result.npz").is_file() and (rerun_dir / "replay.rrd").is_file()


def _document(tmp_path: Path) -> dict:
    import tomllib

    return tomllib.loads((tmp_path / "spec.toml").read_text(encoding="utf-8"))


def test_rows_do_not_depend_on_the_chunk_size(tmp_path: Path) -> None:
    spec = spec_from_document(_document_from(SPEC))
    tables = []
    for chunk in (3, 8):
        out = tmp_path / f"chunk{chunk}"
        run_campaign(spec.with_overrides(chunk=chunk), out, progress=False)
        tables.append(pd.read_parquet(out / "runs.parquet"))
    pd.testing.assert_frame_equal(tables[0], tables[1], check_exact=True)


def _document_from(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)


def test_a_killed_campaign_restarts_with_only_the_missing_chunks(tmp_path: Path) -> None:
    """SIGKILL the CLI once its first chunk is written; the restart runs only the rest and
    ends with exactly ``samples`` rows, equal to an uninterrupted campaign's."""
    text = SPEC.replace("chunk = 3", "chunk = 1").replace("samples = 8", "samples = 4")
    spec_file, out = _write(tmp_path, text), tmp_path / "out"
    command = [sys.executable, "-m", "spaceslew", "campaign", str(spec_file), "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    process = subprocess.Popen([*command, "--no-progress"], env=env, stdout=subprocess.DEVNULL)
    chunks = out / "chunks" / "smooth"
    deadline = time.monotonic() + 120.0
    while not list(chunks.glob("0*.parquet")) and time.monotonic() < deadline:
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait()
    written = {p: p.stat().st_mtime_ns for p in chunks.glob("0*.parquet")}
    assert 1 <= len(written) < 4 and not (out / "runs.parquet").exists()
    spec = spec_from_document(_document_from(text))
    run_campaign(spec, out, progress=False)
    assert all(p.stat().st_mtime_ns == t for p, t in written.items())  # not re-run
    again = pd.read_parquet(out / "runs.parquet")
    assert len(again) == spec.samples and not again.duplicated(["law", "index"]).any()
    run_campaign(spec, tmp_path / "whole", progress=False)
    whole = pd.read_parquet(tmp_path / "whole" / "runs.parquet")
    pd.testing.assert_frame_equal(whole, again, check_exact=True)


def test_a_different_campaign_in_the_same_directory_is_refused(tmp_path: Path) -> None:
    spec = spec_from_document(_document_from(SPEC))
    out = tmp_path / "out"
    run_campaign(spec.with_overrides(samples=2), out, progress=False)
    with pytest.raises(ValueError, match="different campaign"):
        run_campaign(spec.with_overrides(samples=3), out, progress=False)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("[dispersions.hub_inertia]", "[dispersions.hub_mass]", "unknown dispersed parameter"),
        ("relative = 0.2", "relative = -0.2", "must be >= 0"),
        ('kind = "truncnormal"', 'kind = "normal"', "can give -inf"),
        ("relative = 0.2", "relative = 1.0", "can give 0.0"),
        ("samples = 8", "samples = 0", "samples must be >= 1"),
        ('law = "smooth"', 'law = "smoooth"', "unknown law"),
        (
            '[dispersions.initial_error]\nkind = "truncnormal"',
            '[dispersions.target_acceleration]\nkind = "normal"',
            "|I a| = ",
        ),
        ('kind = "truncnormal"', 'kind = "uniform"\nclip = 2.0', "clip is for"),
    ],
)
def test_a_bad_spec_is_one_line_and_exit_2_before_any_run(
    tmp_path: Path, capsys, old: str, new: str, message: str
) -> None:
    assert old in SPEC
    out = tmp_path / "out"
    status = main(["campaign", str(_write(tmp_path, SPEC.replace(old, new))), "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and message in err and err.count("\n") == 1
    assert not out.exists()


def test_local_cluster_gives_the_same_rows(tmp_path: Path) -> None:
    """Two real Dask workers (LocalCluster) against the in-process run."""
    pytest.importorskip("dask.distributed")
    spec = spec_from_document(_document_from(SPEC)).with_overrides(samples=4, chunk=2)
    local, cluster = tmp_path / "local", tmp_path / "cluster"
    run_campaign(spec, local, progress=False)
    run_campaign(spec, cluster, scheduler="local", progress=False)
    pd.testing.assert_frame_equal(
        pd.read_parquet(local / "runs.parquet"),
        pd.read_parquet(cluster / "runs.parquet"),
        check_exact=True,
    )
    shutil.rmtree(cluster)


def test_mujoco_campaign_rows_do_not_depend_on_chunk_or_threads(tmp_path: Path) -> None:
    text = SPEC.replace('plant = "modal"', 'plant = "mujoco"\nn_segments = 3')
    spec = spec_from_document(_document_from(text.replace("duration = 1.5", "duration = 0.3")))
    spec = spec.with_overrides(samples=4)
    tables = []
    for chunk, threads in ((2, 1), (4, 2)):
        out = tmp_path / f"c{chunk}"
        run_campaign(spec.with_overrides(chunk=chunk), out, threads=threads, progress=False)
        tables.append(pd.read_parquet(out / "runs.parquet"))
    pd.testing.assert_frame_equal(tables[0], tables[1], check_exact=True)
    assert (tables[0]["status"] == "ok").all()
    alone = run(spec.scenario(3, "smooth", 0.3))
    assert tables[0].iloc[3]["max_elastic_energy"] == pytest.approx(
        alone.metrics()["max_elastic_energy"], rel=1e-9
    )


def test_wilson_interval_limits() -> None:
    """None or all of n: the interval is [0, z^2/(n+z^2)] or its mirror; it holds p."""
    from spaceslew.viz.campaign_figures import Z_95, wilson_interval

    n = 40
    assert wilson_interval(0, n) == (0.0, pytest.approx(Z_95**2 / (n + Z_95**2)))
    assert wilson_interval(n, n) == (pytest.approx(n / (n + Z_95**2)), 1.0)
    low, high = wilson_interval(12, n)
    assert low < 12 / n < high


def test_figures_of_a_campaign_where_no_run_settles(tmp_path: Path) -> None:
    spec = spec_from_document(_document_from(SPEC.replace("duration = 1.5", "duration = 0.2")))
    run_campaign(spec.with_overrides(samples=3), tmp_path / "out", progress=False)
    runs = pd.read_parquet(tmp_path / "out" / "runs.parquet")
    assert runs["settle_time"].isna().all()
    assert (tmp_path / "out" / "figures" / "pass_fraction.png").stat().st_size > 0


def test_a_law_unstable_at_the_control_period_is_refused_before_any_run(tmp_path, capsys):
    from spaceslew.cli import main

    spec = tmp_path / "unstable.toml"
    spec.write_text(
        '[campaign]\nsamples = 4\nseed = 1\nplant = "modal"\nlaw = "smooth"\n'
        'angle_deg = 15.0\n[settings]\ntanh_unit = "deg"\n'
        '[dispersions.flexural_rigidity]\nkind = "uniform"\nrelative = 0.2\n',
        encoding="utf-8",
    )
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out)]) == 2
    assert "max_stable_step()" in capsys.readouterr().err and not out.exists()


def test_a_second_campaign_into_the_same_directory_is_refused(tmp_path):
    from spaceslew.io.run_dir import OutputBusyError, output_lock
    from spaceslew.studies.campaign import run_campaign
    from spaceslew.studies.campaign_spec import load_spec

    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[campaign]\nsamples = 2\nseed = 1\nplant = "modal"\nlaw = "smooth"\n'
        "angle_deg = 15.0\nduration = 0.5\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    with output_lock(out):  # as another campaign would hold it
        with pytest.raises(OutputBusyError, match="PID"):
            run_campaign(load_spec(spec), out, progress=False)
    assert run_campaign(load_spec(spec), out, progress=False)["ok_runs"] == 2
