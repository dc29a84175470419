"""``bodypad demo`` end to end: the real pipeline on the synthetic world, and its error paths."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from bodypad_demo.game import Rules

ROOT = Path(__file__).resolve().parents[2]


def bodypad(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    exe = shutil.which("bodypad")
    cmd = [exe] if exe else [sys.executable, "-c", "import sys; from bodypad.cli import main; sys.exit(main())"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


@pytest.mark.slow  # the whole game through the real pipeline: ~40 s of synthetic play
def test_demo_plays_a_whole_game_from_yes_to_exit(tmp_path: Path) -> None:
    out = tmp_path / "summary.json"
    run = bodypad("demo", "--json", str(out), timeout=560)
    assert run.returncode == 0, run.stderr[-2000:]
    s = json.loads(out.read_text())
    # the pipeline read the scripted player's poses from the rendered images:
    assert s["started_on"] == "yes", s
    assert s["ended_on"] == "exit", s
    assert s["rounds_played"] == Rules().rounds and s["rounds_matched"] >= 3, s
    assert s["score"] > 0 and s["frames"] > 500
    assert s["commands"][0] in ("yes", "t-pose") and s["commands"][-1] == "exit"
    text = run.stdout
    assert "started on : yes" in text and "ended on   : exit" in text and "fps" in text


@pytest.mark.parametrize("args, needle", [
    (["--video", "out.avi"], ".mp4"),
    (["--rounds", "0"], "--rounds"),
    (["--source", "nosuch://x"], "nosuch"),
    (["--source", "no-scheme"], "scheme"),
    (["--subject", "giant"], "invalid choice"),
])
def test_bad_input_is_exit_2_with_a_message(args: list[str], needle: str) -> None:
    run = bodypad("demo", *args, timeout=120)
    assert run.returncode == 2, (run.returncode, run.stderr)
    assert needle in run.stderr and "Traceback" not in run.stderr


def test_a_bad_config_file_is_exit_2_naming_the_key(tmp_path: Path) -> None:
    bad = tmp_path / "pad.toml"
    bad.write_text("[segment]\nadapt_rat = 0.0\n", encoding="utf-8")
    run = bodypad("demo", "--config", str(bad), timeout=120)
    assert run.returncode == 2 and "adapt_rat" in run.stderr and str(bad) in run.stderr
