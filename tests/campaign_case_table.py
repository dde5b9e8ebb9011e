# ruff: noqa: E501 - a table of cases, one per line
"""The table of hostile cases (tests/campaign_cases.py runs them), by class."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from campaign_cases import (
    BASE,
    Case,
    _campaign,
    _edit,
    _rerun,
    chunk,
    finished,
    relist,
    run_dir,
    same_rows,
    spec_file,
    untouched,
    user_dir,
)

from spaceslew.io.run_dir import output_lock


def _then(setup, argv):
    """An argv function that runs ``setup(tmp)`` first."""

    def make(tmp: Path) -> list[str]:
        setup(tmp)
        return argv(tmp)

    return make


def directory_cases() -> list[Case]:
    c = "campaign directory"
    out = lambda tmp: _campaign(tmp)  # noqa: E731
    restart = lambda setup: _then(lambda t: setup(finished(t)), out)  # noqa: E731
    cases = [
        Case(c, f"user dir holding {n}", _then(lambda t, n=n: user_dir(t, n, name="c"), out),
             words=("c",), after=untouched("c", n))
        for n in ("runs.parquet", "campaign.json", "spec.json", "notes.txt", "manifest.json")
    ]  # fmt: skip
    cases += [
        Case(c, "a run directory", _then(lambda t: run_dir(t, "c"), out), words=("run directory",)),
        Case(c, "a foreign file at the top", restart(lambda d: (d / "notes.txt").write_text("mine")),
             words=("notes.txt",), after=untouched("c", "notes.txt")),
        Case(c, "a foreign file in figures/", restart(lambda d: (d / "figures" / "x.png").write_text("mine")),
             words=("figures/x.png",), after=untouched("c/figures", "x.png")),
        Case(c, "spec.json edited", restart(lambda d: _edit(d / "spec.json", '"samples": 8', '"samples": 9')),
             words=("spec.json", "does not match")),
        Case(c, "manifest.json garbage", restart(lambda d: (d / "manifest.json").write_text("{x")),
             words=("manifest.json", "corrupt")),
        Case(c, "manifest.json of another kind", restart(lambda d: _edit(d / "manifest.json", '"campaign"', '"album"')),
             words=("manifest.json", "kind")),
        Case(c, "a chunk of garbage", restart(lambda d: chunk(d).write_bytes(b"garbage")), ok=True, after=same_rows()),
        Case(c, "a chunk truncated", restart(lambda d: chunk(d).write_bytes(chunk(d).read_bytes()[:100])),
             ok=True, after=same_rows()),
        Case(c, "a chunk deleted", restart(lambda d: chunk(d).unlink()), ok=True, after=same_rows()),
        Case(c, "a chunk swapped for another", restart(lambda d: chunk(d, 1).write_bytes(chunk(d, 0).read_bytes())),
             ok=True, after=same_rows()),
        Case(c, "foo.parquet under chunks/", restart(lambda d: (d / "chunks" / "smooth" / "foo.parquet").write_text("x")),
             ok=True, after=same_rows()),
        Case(c, "an unlisted chunk-named file", restart(lambda d: shutil.copy(chunk(d, 0), d / "chunks" / "smooth" / "000000000-000000002.parquet")),
             ok=True, after=same_rows()),
        Case(c, "campaign.json edited, restarted", restart(lambda d: _edit(d / "campaign.json", '"seed": 7', '"seed": 8')),
             ok=True, after=same_rows()),
        Case(c, "runs.parquet deleted, restarted", restart(lambda d: (d / "runs.parquet").unlink()), ok=True, after=same_rows()),
        Case(c, "a killed write's temporary", restart(lambda d: (d / ".runs.parquet.abcd1234.parquet").write_text("x")),
             ok=True, after=lambda t: "temporary left" if (t / "c" / ".runs.parquet.abcd1234.parquet").exists() else None),
        Case(c, "--out is a file", _then(lambda t: (t / "c").write_text("mine"), out), words=("c",)),
        Case(c, "--out under a file", _then(lambda t: (t / "f").write_text("mine"), lambda t: _campaign(t, "f/c")), words=("f",)),
        Case(c, "a campaign chunk dir replaced by a file", restart(lambda d: (shutil.rmtree(d / "figures"), (d / "figures").write_text("mine"))),
             words=("figures",)),
    ]  # fmt: skip
    for via in ("symlink", "dot", "trailing slash", "dotdot"):
        cases.append(Case(c, f"a second writer through {via}", _locked_argv(via), words=("PID",)))
    return cases


def _locked_argv(via: str):
    """The campaign's directory locked (as by another campaign), reached through ``via``."""

    def make(tmp: Path) -> list[str]:
        directory = finished(tmp)
        lock = output_lock(directory)
        lock.__enter__()
        _HELD.append(lock)
        if via == "symlink":
            (tmp / "link").symlink_to(directory)
            target = str(tmp / "link")
        elif via == "dot":
            os.chdir(directory)
            target = "."
        elif via == "trailing slash":
            target = f"{directory}/"
        else:
            (tmp / "sub").mkdir()
            target = str(tmp / "sub" / ".." / "c")
        return ["campaign", spec_file(tmp), "--out", target, "--no-progress"]

    return make


_HELD: list = []


def release_locks() -> None:
    while _HELD:
        _HELD.pop().__exit__(None, None, None)


def rerun_cases() -> list[Case]:
    r = "campaign rerun"
    cases = [
        Case(r, "into a user's directory", _then(lambda t: (finished(t), user_dir(t, "summary.json", name="r2")), _rerun),
             words=("r2", "manifest.json"), after=untouched("r2", "summary.json")),
        Case(r, "over a slew run directory", _then(lambda t: (finished(t), run_dir(t, "r2")), _rerun), ok=True,
             after=_whole_run("r2")),
        Case(r, "into the campaign's own directory", _then(finished, lambda t: _rerun(t, "c", "c")),
             words=("campaign directory",)),
        Case(r, "into another campaign", _then(lambda t: (finished(t), finished(t, "d")), lambda t: _rerun(t, "c", "d")),
             words=("campaign directory",)),
        Case(r, "an unfinished campaign", _then(lambda t: (finished(t), (t / "c" / "campaign.json").unlink()), _rerun),
             words=("not a finished campaign",)),
        Case(r, "campaign.json seed edited", _then(lambda t: _edit(finished(t) / "campaign.json", '"seed": 7', '"seed": 8'), _rerun),
             words=("campaign.json", "does not match")),
        Case(r, "seed edited, manifest too", _then(lambda t: (_edit(finished(t) / "campaign.json", '"seed": 7', '"seed": 8'),
                                                                relist(t / "c", "campaign.json")), _rerun),
             words=("seed",)),
        Case(r, "campaign.json missing a key", _then(lambda t: (_drop_key(finished(t) / "campaign.json", "duration"),
                                                                  relist(t / "c", "campaign.json")), _rerun),
             words=("corrupt", "duration")),
        Case(r, "campaign.json not JSON", _then(lambda t: ((finished(t) / "campaign.json").write_text("{"),
                                                             relist(t / "c", "campaign.json")), _rerun),
             words=("corrupt",)),
        Case(r, "campaign.json a JSON list", _then(lambda t: ((finished(t) / "campaign.json").write_text("[]"),
                                                                relist(t / "c", "campaign.json")), _rerun),
             words=("corrupt",)),
        Case(r, "runs.parquet garbage", _then(lambda t: ((finished(t) / "runs.parquet").write_bytes(b"x"),
                                                           relist(t / "c", "runs.parquet")), _rerun),
             words=("runs.parquet", "corrupt")),
        Case(r, "index out of range", _then(finished, lambda t: [*_rerun(t)[:3], "--index", "8", "--out", str(t / "r2")]),
             words=("indices 0..7",)),
        Case(r, "a law not flown", _then(finished, lambda t: _rerun(t, "c", "r2", "--law", "zvd")), words=("zvd",)),
        Case(r, "two laws", _then(finished, lambda t: _rerun(t, "c", "r2", "--law", "zvd", "smooth")), words=("one law",)),
        Case(r, "no such directory", lambda t: _rerun(t, "nothing"), words=("nothing",)),
        Case(r, "a run directory", _then(lambda t: run_dir(t, "c"), _rerun), words=("run directory",)),
        Case(r, "an empty directory", _then(lambda t: (t / "c").mkdir(), _rerun), words=("empty",)),
        Case(r, "no --index", _then(finished, lambda t: ["campaign", "rerun", str(t / "c"), "--out", str(t / "r2")]),
             words=("--index",)),
        Case(r, "reproduces its row", _then(finished, _rerun), ok=True, after=_whole_run("r2")),
    ]  # fmt: skip
    for flag, value in (("--plant", "modal"), ("--samples", "3"), ("--keep-series", "1"),
                        ("--scheduler", "local"), ("--chunk", "2"), ("--threads", "1"),
                        ("--scheduler-timeout", "5"), ("--verbose", None)):  # fmt: skip
        extra = (flag,) if value is None else (flag, value)
        cases.append(Case(r, f"with {flag}", _then(finished, lambda t, e=extra: _rerun(t, "c", "r2", *e)),
                          words=(flag, "ignored")))  # fmt: skip
    return cases


def _drop_key(path: Path, key: str) -> None:
    document = json.loads(path.read_text(encoding="utf-8"))
    del document[key]
    path.write_text(json.dumps(document), encoding="utf-8")


def _whole_run(name: str):
    def check(tmp: Path) -> str | None:
        from spaceslew.sim.results import load_result

        directory = tmp / name
        manifest = json.loads((directory / "manifest.json").read_text(encoding="utf-8"))
        listed = set(manifest["files"]) | {"manifest.json"}
        on_disk = {p.name for p in directory.iterdir()}
        if listed != on_disk:
            return f"mixed run directory: {sorted(on_disk)} vs {sorted(listed)}"
        result = load_result(directory)
        return None if result.metadata.get("campaign_index") == 3 else "not run 3"

    return check


def option_cases() -> list[Case]:
    o = "options"
    return [
        Case(o, "campaign --index", lambda t: _campaign(t, "c", "--index", "3"), words=("--index",)),
        Case(o, "campaign DIR2", lambda t: [*_campaign(t), "extra"], words=("extra",)),
        Case(o, "--scheduler-timeout alone", lambda t: _campaign(t, "c", "--scheduler-timeout", "5"),
             words=("--scheduler-timeout",)),
        Case(o, "--verbose alone", lambda t: _campaign(t, "c", "--verbose"), words=("--verbose",)),
        Case(o, "--scheduler-timeout 61", lambda t: _campaign(t, "c", "--scheduler", "local", "--scheduler-timeout", "61"),
             words=("60",)),
        Case(o, "--law smooth smooth", lambda t: _campaign(t, "c", "--law", "smooth", "smooth"), words=("more than once",)),
        Case(o, "--samples 0", lambda t: _campaign(t, "c", "--samples", "0"), words=("--samples",)),
        Case(o, "--chunk -1", lambda t: _campaign(t, "c", "--chunk", "-1"), words=("--chunk",)),
        Case(o, "--keep-series 1 is replayable", _keep_and_replay, ok=True),
    ]  # fmt: skip


def _keep_and_replay(tmp: Path) -> list[str]:
    finished(tmp, keep=1)
    return [
        "replay",
        str(tmp / "c" / "series" / "smooth" / "run_000000000"),
        "-o",
        str(tmp / "x.rrd"),
    ]


def address_cases() -> list[Case]:
    d = "Dask address"
    addresses = ("foo", "", "127.0.0.1:99999", "127.0.0.1:0", "http://127.0.0.1:80", "tcp://:1",
                 "tcp://127.0.0.1", ":8786", "127.0.0.1:-5", "tcp://127.0.0.1:8786/x", " 127.0.0.1:8786")  # fmt: skip
    return [
        Case(d, f"--scheduler {a!r}", lambda t, a=a: _campaign(t, "c", "--scheduler", a), words=("--scheduler",))
        for a in addresses
    ]  # fmt: skip


def _spec(text: str):
    return lambda t: ["campaign", spec_file(t, text), "--out", str(t / "c"), "--no-progress"]


def _with(extra: str, old: str = "", new: str = "") -> str:
    return (BASE.replace(old, new) if old else BASE) + extra


SPEC_CASES = [  # (name, spec text, words; () = runs)
    (
        "sample_period 100 s",
        _with("[sensors]\nsample_period = 100.0\n"),
        ("sample_period", "t_rigid"),
    ),
    ("sample_period 0.13 s", _with("[sensors]\nsample_period = 0.13\n"), ("sample_period",)),
    ("sample_period 0.2 s", _with("[sensors]\nsample_period = 0.2\n"), ("sample_period",)),
    (
        "sample_period 1.5 control periods",
        _with("[sensors]\nsample_period = 0.0015\n"),
        ("sample_period",),
    ),
    ("angle 0", _with("", "angle_deg = 15.0", "angle_deg = 0.0"), ("angle_deg", "0")),
    ("initial_error_deg 0", _with("", "angle_deg = 15.0", "initial_error_deg = 0.0"), ("0",)),
    (
        "initial error through 0",
        _with('[dispersions.initial_error]\nkind = "uniform"\nabsolute = 0.5\n'),
        ("initial_error", "0"),
    ),
    (
        "initial error normal",
        _with('[dispersions.initial_error]\nkind = "normal"\nabsolute = 0.01\n'),
        ("initial_error",),
    ),
    (
        "n_segments on modal",
        _with("", "chunk = 4", "chunk = 4\nn_segments = 20"),
        ("n_segments", "modal"),
    ),
    (
        "deadband dispersed beyond max_torque",
        _with(
            '[actuator]\ndeadband = 1.0\n[dispersions."actuator.deadband"]\nkind = "uniform"\nabsolute = 0.5\n[dispersions.max_torque]\nkind = "uniform"\nabsolute = 3.9\n'
        ),
        ("deadband", "max_torque"),
    ),
    (
        "quantum dispersed beyond max_torque",
        _with(
            '[actuator]\ntorque_quantum = 3.0\n[dispersions."actuator.torque_quantum"]\nkind = "uniform"\nabsolute = 2.5\n'
        ),
        ("torque_quantum",),
    ),
    (
        "max_torque below a fixed deadband",
        _with(
            '[actuator]\ndeadband = 0.5\n[dispersions.max_torque]\nkind = "uniform"\nabsolute = 4.8\n'
        ),
        ("deadband", "max_torque"),
    ),
    (
        "wheel speed normal beyond its limit",
        _with(
            '[actuator]\nmax_wheel_speed = 100.0\n[dispersions."actuator.initial_wheel_speed"]\nkind = "normal"\nabsolute = 20.0\n'
        ),
        ("initial_wheel_speed",),
    ),
    (
        "wheel speed uniform beyond its limit",
        _with(
            '[actuator]\nmax_wheel_speed = 100.0\ninitial_wheel_speed = 90.0\n[dispersions."actuator.initial_wheel_speed"]\nkind = "uniform"\nabsolute = 20.0\n'
        ),
        ("initial_wheel_speed",),
    ),
    (
        "wheel limit below a fixed speed",
        _with(
            '[actuator]\nmax_wheel_speed = 100.0\ninitial_wheel_speed = 90.0\n[dispersions."actuator.max_wheel_speed"]\nkind = "uniform"\nabsolute = 20.0\n'
        ),
        ("max_wheel_speed",),
    ),
    (
        "a law twice",
        _with("", 'law = "smooth"', 'law = ["smooth", "smooth"]'),
        ("more than once",),
    ),
    ("samples 1e9 (a float)", _with("", "samples = 8", "samples = 1e9"), ("samples", "integer")),
    ("samples 10^8", _with("", "samples = 8", "samples = 100000000"), ("--force", "wall time")),
    (
        "docs example before the fix",
        _with(
            '[actuator]\nmotor_time_constant = 0.02\n[dispersions."actuator.motor_time_constant"]\nkind = "uniform"\nrelative = 0.5\n[dispersions."sensors.attitude_noise"]\nkind = "uniform"\nabsolute = 1e-5\n'
        ),
        ("attitude_noise", "nominal 0"),
    ),
    (
        "docs example",
        _with(
            '[actuator]\nmotor_time_constant = 0.02\n[sensors]\nattitude_noise = 2e-5\n[dispersions."actuator.motor_time_constant"]\nkind = "uniform"\nrelative = 0.5\n[dispersions."sensors.attitude_noise"]\nkind = "uniform"\nabsolute = 1e-5\n'
        ),
        (),
    ),
    ("control_dt 0.2", _with("", "chunk = 4", "chunk = 4\ncontrol_dt = 0.2"), ("control_dt",)),
    ("control_dt 0", _with("", "chunk = 4", "chunk = 4\ncontrol_dt = 0.0"), ("control_dt",)),
    (
        "unreachable target",
        _with("", "chunk = 4", "chunk = 4\ntarget_accel_deg_s2 = 100.0"),
        ("|I a|",),
    ),
    ("a sub-table in [campaign]", _with("[campaign.x]\n"), ("x",)),
    (
        "unbounded error without duration",
        _with(
            '[dispersions.initial_error]\nkind = "normal"\nabsolute = 0.01\n',
            "duration = 2.0",
            "initial_error_rate_deg_s = 1.0",
        ),
        ("duration",),
    ),
    ("an unknown key", _with("", "chunk = 4", "chunk = 4\ncolour = 1"), ("colour",)),
    ("an unknown table", _with("[extras]\nx = 1\n"), ("extras",)),
    ("[campaign] not a table", "campaign = 3\n", ("[campaign]", "table")),
    (
        "[dispersions] not a table",
        "dispersions = 3\n" + BASE.split("[dispersions")[0],
        ("[dispersions]",),
    ),
    (
        "an integer dispersed",
        _with('[dispersions.n_appendages]\nkind = "uniform"\nabsolute = 1.0\n'),
        ("n_appendages",),
    ),
    ("kind gamma", _with("", 'kind = "uniform"', 'kind = "gamma"'), ("kind",)),
    (
        "relative and absolute",
        _with("", "relative = 0.2", "relative = 0.2\nabsolute = 1.0"),
        ("exactly one",),
    ),
    (
        "a negative clip",
        _with('[dispersions.hub_inertia]\nkind = "truncnormal"\nrelative = 0.05\nclip = -1.0\n'),
        ("clip",),
    ),
    (
        "damping dispersed beyond its limit",
        _with(
            '[structure]\ndamping_ratio = 0.5\n[dispersions."structure.damping_ratio"]\nkind = "uniform"\nabsolute = 0.6\n'
        ),
        ("damping_ratio",),
    ),
    (
        "sample_period dispersed",
        _with(
            '[sensors]\nsample_period = 0.002\n[dispersions."sensors.sample_period"]\nkind = "uniform"\nabsolute = 0.001\n'
        ),
        ("sample_period",),
    ),
    ("a setting no law takes", _with("", "T1 = 0.35", "T1 = 0.35\nzeta = 0.1"), ("zeta",)),
    ("a setting of the wrong type", _with("", "T1 = 0.35", 'T1 = "x"'), ("T1",)),
    ("delay of 10^6 samples", _with("[sensors]\ndelay_samples = 1000000\n"), ("delay_samples",)),
    (
        "rate on a rest-to-rest law",
        _with("", "chunk = 4", "chunk = 4\ninitial_error_rate_deg_s = 1.0")
        .replace('law = "smooth"', 'law = "time-optimal"')
        .replace("T1 = 0.35", ""),
        ("rest-to-rest",),
    ),
    ("a negative spread", _with("", "relative = 0.2", "relative = -0.2"), (">= 0",)),
    ("a spread reaching 0", _with("", "relative = 0.2", "relative = 1.0"), ("0.0",)),
    (
        "mujoco at 200 segments",
        _with("", 'plant = "modal"', 'plant = "mujoco"\nn_segments = 200'),
        ("--force",),
    ),
    (
        "12 dispersions, every corner checked, run",
        _with(
            "".join(
                f'[dispersions.{n}]\nkind = "uniform"\nrelative = 0.01\n'
                for n in (
                    "hub_inertia",
                    "hub_radius",
                    "appendage_length",
                    "linear_density",
                    "max_torque",
                    "tip_mass",
                )
            )
            + '[actuator]\ndeadband = 0.01\ntorque_quantum = 0.01\n[dispersions."actuator.deadband"]\nkind = "uniform"\nabsolute = 0.001\n[dispersions."actuator.torque_quantum"]\nkind = "uniform"\nabsolute = 0.001\n[dispersions.initial_error]\nkind = "uniform"\nabsolute = 0.01\n[dispersions.target_acceleration]\nkind = "uniform"\nabsolute = 0.001\n[dispersions.initial_error_rate]\nkind = "uniform"\nabsolute = 0.001\n',
            'law = "smooth"',
            'law = "bang-bang"',
        ).replace("T1 = 0.35", ""),
        (),
    ),
    (
        "noise of 1e12 rad, a unit slip",
        _with("[sensors]\nattitude_noise = 1e12\n"),
        ("attitude_noise",),
    ),
    ("damping 1e-15 runs", _with("[structure]\ndamping_ratio = 1e-15\n"), ()),
    ("damping 1e-12 runs", _with("[structure]\ndamping_ratio = 1e-12\n"), ()),
    ("a plain campaign", BASE, ()),
]


def spec_cases() -> list[Case]:
    return [
        Case("spec rules", name, _spec(text), ok=not words, words=words)
        for name, text, words in SPEC_CASES
    ]


def input_cases() -> list[Case]:
    i = "input files"

    def fifo(t: Path) -> str:
        os.mkfifo(t / "fifo.toml")
        return str(t / "fifo.toml")

    def big(t: Path) -> str:
        (t / "big.toml").write_text("".join(f"[t{k}]\n" for k in range(2_500_000)))
        return str(t / "big.toml")

    def write(name: str, data: bytes):
        def make(t: Path) -> str:
            (t / name).write_bytes(data)
            return str(t / name)

        return make

    sources = {
        "a FIFO": fifo, "/dev/zero": lambda t: "/dev/zero", "/dev/urandom": lambda t: "/dev/urandom",
        "a directory": lambda t: str(t), "2.5M tables": big, "empty": write("e.toml", b""),
        "not UTF-8": write("b.toml", b"\xff\xfe[campaign]"), "not TOML": write("n.toml", b"[campaign\n"),
        "missing": lambda t: str(t / "nothing.toml"), "binary zeros": write("z.toml", b"\0" * 100),
    }  # fmt: skip
    cases = []
    for name, source in sources.items():
        cases.append(
            Case(i, f"spec: {name}", lambda t, s=source: ["campaign", s(t), "--out", str(t / "c")])
        )
        cases.append(
            Case(
                i,
                f"--spacecraft: {name}",
                lambda t, s=source: ["slew", "--plant", "modal", "--spacecraft", s(t)],
            )
        )
    return cases


def cost_cases() -> list[Case]:
    k = "cost before work"
    return [
        Case(k, "limits --step 0.001", lambda t: ["limits", "--step", "0.001"], words=("--force", "runs")),
        Case(k, "robustness --samples 10^6", lambda t: ["robustness", "--plant", "modal", "--samples", "1000000"],
             words=("--force",)),
        Case(k, "tolerance --seeds 10^6", lambda t: ["tolerance", "--plant", "modal", "--seeds", "1000000"],
             words=("--force",)),
        Case(k, "figures at 200 segments", lambda t: ["figures", "--n-segments", "200", "--out", str(t / "f")],
             words=("--force",)),
        Case(k, "campaign samples 10^7 on mujoco", _spec(_with("", 'plant = "modal"', 'plant = "mujoco"').replace("samples = 8", "samples = 10000000")),
             words=("--force",)),
    ]  # fmt: skip


def all_cases() -> list[Case]:
    return [*directory_cases(), *rerun_cases(), *option_cases(), *address_cases(),
            *spec_cases(), *input_cases(), *cost_cases()]  # fmt: skip
