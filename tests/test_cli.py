"""The command line: JSON outputs, exit status 2 with one line for bad input."""

import json

import pytest

from spaceslew.cli import main


def run_cli(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_modes_json_lists_inertia_and_frequencies(capsys):
    status, out, _ = run_cli(capsys, "modes", "--json", "--n-modes", "4", "--n-segments", "5")
    doc = json.loads(out)
    assert status == 0
    assert doc["total_inertia"] == pytest.approx(30.666666666666668)
    assert doc["modal_hz"][0] == 0.0 and len(doc["modal_hz"]) == 4
    assert len(doc["mujoco_hz"]) == 4 and doc["n_segments"] == 5
    # the first mode is calibrated; the higher ones converge from above (O(1/N^2))
    assert doc["mujoco_hz"][1] == pytest.approx(doc["modal_hz"][1], rel=1e-6)
    assert doc["mujoco_hz"][2] > doc["modal_hz"][2]


def test_modes_json_always_has_mujoco_frequencies_at_the_default_segments(capsys):
    from spaceslew.models.segments import DEFAULT_N_SEGMENTS

    status, out, _ = run_cli(capsys, "modes", "--json", "--n-modes", "3")
    doc = json.loads(out)
    assert status == 0 and doc["n_segments"] == DEFAULT_N_SEGMENTS
    assert len(doc["mujoco_hz"]) == len(doc["modal_hz"]) == 3


def test_slew_table_gives_every_metric_a_unit_and_never_for_an_unsettled_run(capsys):
    """A 1 s run of a 15 deg slew (t_rigid 2.5 s) cannot have settled."""
    from spaceslew.cli.summary import METRIC_UNITS

    status, out, _ = run_cli(capsys, "slew", "--plant", "modal", "--duration", "1", "--quiet")
    assert status == 0
    head, _, _, *rows = out.strip().splitlines()
    assert "modal plant" in head and "segments" not in head  # no segments on the modal plant
    table = {line.split()[0]: line.split()[1:] for line in rows}
    assert table["settle_time"] == ["never"]  # no unit beside "never": it is no quantity
    assert table["residual_elastic_energy"] == ["never"]
    assert table["peak_torque"][1] == "N·m" and table["final_error_deg"][1] == "deg"
    assert set(table) <= set(METRIC_UNITS)


def test_slew_json_summary_and_out_dir(capsys, tmp_path):
    out_dir = tmp_path / "run"
    status, out, _ = run_cli(
        capsys,
        "slew",
        "--plant",
        "modal",
        "--angle",
        "15",
        "--duration",
        "1.0",
        "--json",
        "--out",
        str(out_dir),
    )
    doc = json.loads(out)
    assert status == 0
    for key in (
        "t_rigid",
        "settle_time",
        "residual_elastic_energy",
        "final_elastic_energy",
        "max_elastic_energy",
        "peak_torque",
        "final_error_deg",
        "torque_sign_changes",
        "plant",
        "law",
        "n_segments",
        "duration",
    ):
        assert key in doc, key
    assert doc["plant"] == "modal" and doc["duration"] == 1.0
    assert {p.name for p in out_dir.iterdir()} == {"result.npz", "summary.json", "manifest.json"}


def run_cli_status(capsys, *argv):
    """Exit status and stderr, whether main returns or argparse exits."""
    try:
        status = main(list(argv))
    except SystemExit as exc:
        status = exc.code
    return status, capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["modes", "--spacecraft", "/nonexistent.toml"], "does not exist"),
        (["slew", "--alpha", "1.0", "--plant", "modal"], "alpha"),
        (["slew", "--angle", "10", "--initial-error", "5"], "not both"),
        (["slew", "--law", "warp-drive"], "available laws"),
        (["slew", "--law", "bang-bang", "--T1", "0.3"], "smooth laws only"),
        (["slew", "--control-dt", "-1"], "control-dt"),
        (["slew", "--n-segments", "0"], "integer >= 1"),
        (["slew", "--angle", "nan"], "finite"),
        (["slew", "--rerun"], "--out"),
        (["slew", "--plant", "abacus"], "invalid choice"),
        (["teleport"], "invalid choice"),
        (["slew", "--plant", "modal", "--duration", "1e12"], "at most"),
        (["slew", "--plant", "modal", "--out", __file__], "is a file"),
        (["modes", "--n-segments", "100000"], "<= 200"),
        (["replay", "/nonexistent/run"], "no saved result"),
        (["replay", "/nonexistent/run", "-o", "/"], "is a directory"),
        (["figures", "--out", __file__], "is a file"),
        (["compare", "--angle", "0"], "non-zero"),
        (["tune", "--seed", "-1"], ">= 0"),
        (["robustness", "--laws", "zv", "zv", "--samples", "1"], "more than once"),
        (["r2p2", "--scenario", "sideways"], "invalid choice"),
        # the same rule in every command: a zero slew, and --n-segments with no MuJoCo plant
        (["slew", "--angle", "0"], "non-zero"),
        (["tune", "--angle", "0"], "non-zero"),
        (["robustness", "--angle", "0"], "non-zero"),
        (["r2p2", "--scenario", "synchronized", "--angle", "0"], "nothing to do"),
        (["slew", "--plant", "modal", "--n-segments", "10"], "MuJoCo's segments"),
        (["compare", "--plant", "modal", "--n-segments", "10"], "MuJoCo's segments"),
        (["robustness", "--n-segments", "10"], "MuJoCo's segments"),
        (["tune", "--confirm-plant", "none", "--n-segments", "10"], "MuJoCo's segments"),
        (
            ["r2p2", "--scenario", "synchronized", "--plant", "rigid", "--n-segments", "4"],
            "MuJoCo's segments",
        ),
        (
            ["figures", "--out", "/tmp/x", "--plant", "modal", "--n-segments", "4"],
            "MuJoCo's segments",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, fragment):
    status, err = run_cli_status(capsys, *argv)
    assert status == 2
    assert len(err.strip().splitlines()) == 1, err
    assert fragment in err


def test_bad_spacecraft_file_names_the_field(capsys, tmp_path):
    path = tmp_path / "sc.toml"
    path.write_text("[spacecraft]\nflexural_rigidity = -3.0\n")
    status, _, err = run_cli(capsys, "modes", "--spacecraft", str(path))
    assert status == 2 and "flexural_rigidity" in err and "-3.0" in err
    assert len(err.strip().splitlines()) == 1
