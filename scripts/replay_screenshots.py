"""Screenshots of the rerun viewer showing the README's replays, made headless.

    python scripts/replay_screenshots.py --out DIR [--keep DIR]   # e.g. --out shots
    python scripts/replay_screenshots.py --out docs/figures       # replace the README's

For each case (the Fig 3 slew of the spacecraft and the synchronised R2P2 slew, both on
MuJoCo) the script runs the slew, writes its replay exactly as ``spaceslew ... --rerun``
does, and opens it in the rerun viewer under a virtual X server::

    CI=1 xvfb-run -a rerun replay.rrd --screenshot-to shot.png --window-size 1600x1000

The replay is written by the scene's own writer with one change to its layout: the time
cursor at the end of the run (``play_state="following"``, time panel hidden), so every
panel shows the whole slew. (A separate ``.rbl`` blueprint file given to the viewer
beside the recording is applied or not depending on which loads first.) The viewer renders
on the CPU (llvmpipe: Debian packages ``xvfb`` and ``mesa-vulkan-drivers``; ``xdotool``
moves the pointer off the data). The PNG,
saved by the viewer at twice the window size, is halved to 1600x1000 and written to
``--out`` (required: the tracked docs/figures/ only when asked) as
``replay_<case>.png``. ``CI=1`` keeps the viewer's usage analytics off.
About 1 minute per case on 2 cores (the MuJoCo run, then ~30 s for the viewer).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from spaceslew.r2p2.scenario import R2P2Scenario  # noqa: E402  (after the path is set)
from spaceslew.sim.results import SlewResult  # noqa: E402
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest  # noqa: E402
from spaceslew.viz.recording import (  # noqa: E402
    Scene,
    rerun_cli,
    rerun_cli_env,
    rerun_module,
    write_scene,
)
from spaceslew.viz.replay import REPLAY_FILE, SCENES  # noqa: E402

#: Viewer window, px (the PNG is written at twice this size on the virtual display).
WINDOW = (1600, 1000)
#: px, where the pointer is put once the viewer runs (xdotool, if installed): an empty
#: corner of the 3D view, so that no hover tooltip covers the screenshot (the virtual
#: display's pointer starts at its centre).
POINTER = (5, 300)
#: s after the viewer starts at which the pointer is moved (once its window is mapped).
POINTER_DELAY_S = 4
#: s, the most the viewer may take to load a replay and save its screenshot.
VIEWER_TIMEOUT_S = 300


def _fig3() -> SlewResult:
    from spaceslew.sim.simulate import run

    return run(rest_to_rest(15.0, settings=dict(FIG3_SETTINGS)), progress=True)


def _r2p2() -> SlewResult:
    from spaceslew.r2p2.simulate import run

    return run(R2P2Scenario(scenario="synchronized"), progress=True)


#: case -> (what it is, how to run it, bending exaggeration): the replays the README shows.
CASES: dict[str, tuple[str, Callable[[], SlewResult], float]] = {
    "fig3": (
        "spaceslew slew --angle 15 --T1 0.35 --alpha 0.93 --beta 0.97 --out run; "
        "spaceslew replay run --exaggeration 20",
        _fig3,
        20.0,
    ),
    "r2p2": ("spaceslew r2p2 --scenario synchronized --rerun", _r2p2, 1.0),
}


def at_end(scene: Scene) -> Scene:
    """``scene`` with its layout's time cursor at the end of the run."""

    def blueprint(result: SlewResult, exaggeration: float = 1.0) -> object:
        layout = scene.blueprint(result, exaggeration)
        rrb = rerun_module().blueprint
        layout.time_panel = rrb.TimePanel(state="hidden", play_state="following")
        return layout

    return replace(scene, blueprint=blueprint)


def screenshot(replay: Path, png: Path) -> Path:
    """The viewer's screenshot of ``replay``, halved to WINDOW."""
    from PIL import Image

    rerun = rerun_cli()
    if rerun is None or shutil.which("xvfb-run") is None:
        raise SystemExit("needs the rerun CLI (rerun-sdk) and xvfb-run (Debian: xvfb)")
    size = f"{WINDOW[0]}x{WINDOW[1]}"
    command = ["xvfb-run", "-a"]
    if shutil.which("xdotool") is not None:  # the pointer off the data: no hover tooltip
        move = f"(sleep {POINTER_DELAY_S}; xdotool mousemove {POINTER[0]} {POINTER[1]}) &"
        command += ["sh", "-c", f'{move} exec "$0" "$@"']
    command += [str(rerun), str(replay), "--screenshot-to", str(png), "--window-size", size]
    env = {**rerun_cli_env(), "CI": "1"}
    subprocess.run(command, check=True, env=env, timeout=VIEWER_TIMEOUT_S, capture_output=True)
    with Image.open(png) as image:
        image.convert("RGB").resize(WINDOW, Image.Resampling.LANCZOS).save(png, optimize=True)
    return png


def _result(case: str, run_case: Callable[[], SlewResult], keep: Path | None) -> SlewResult:
    """The case's run: loaded from ``keep/<case>/`` if a previous call kept it there,
    else run (and kept there with ``--keep``)."""
    from spaceslew.sim.results import load_result, save_result

    saved = None if keep is None else keep / case / "run"
    if saved is not None and (saved / "result.npz").is_file():
        return load_result(saved)
    result = run_case()
    if saved is not None:
        save_result(result, saved)
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, required=True, help="PNG directory (docs/figures: the README's)"
    )
    parser.add_argument(
        "--keep", type=Path, default=None, help="keep the runs in DIR (and reuse them from it)"
    )
    parser.add_argument("--only", nargs="+", choices=sorted(CASES), default=sorted(CASES))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as scratch:
        work = args.keep or Path(scratch)
        for case in args.only:
            what, run_case, exaggeration = CASES[case]
            print(f"{case}: {what}", file=sys.stderr)
            result = _result(case, run_case, args.keep)
            scene = at_end(SCENES[result.metadata.get("system", "spacecraft")])
            replay = write_scene(scene, result, work / case / REPLAY_FILE, exaggeration)
            shot = screenshot(replay, work / case / "shot.png")
            shutil.copyfile(shot, args.out / f"replay_{case}.png")
            print(args.out / f"replay_{case}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
