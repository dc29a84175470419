"""Rows 4, 6, 7, 8 on the synthetic world through a real pad and the full pipeline.

- camera stops delivering mid-session / comes back (``None`` images for 1.6 s),
- empty scene, player leaves and re-enters (scenario ``leave_return``),
- a bystander walks through the edge of the view (scenario ``bystander``),
- a sudden lighting change (scenario ``lighting_step``: light drops to 72 %).

Each world is rendered and tracked once (scenes.py, cached); each test
asserts on its own segment. These runs take minutes of wall time on a shared
machine, so they are ``slow``; the same device logic is covered in the default
suite by test_camera_loss.py and test_leave_return.py (scripted / oracle fits).
"""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.pose import BOW, Y_POSE

from .scenes import bystander_lighting_run, leave_return_run

pytestmark = pytest.mark.slow

COMMAND_POSE = {"yes": Y_POSE, "exit": BOW}
RECOVERY_S = 2.0
"""Documented: after a lighting step, tracking is back within this many seconds (docs/troubleshooting.md)."""


def false_commands(run) -> list:
    """Commands fired with no true onset of their pose within hold + 0.5 s before (CONVENTIONS §6 matching)."""
    from bodypad.models.config import InterpretConfig

    w = int(round((InterpretConfig().hold_s + 0.5) * run.fps))
    bad = []
    for ev in run.of("command"):
        lo = max(0, ev.frame - w)
        if not any(run.poses[i] == COMMAND_POSE.get(ev.name) for i in range(lo, ev.frame + 1)):
            bad.append((ev.frame, ev.name))
    return bad


def tracked_fraction(run, a: int, b: int) -> float:
    seg = run.tracking[a:b]
    return sum(s == "tracked" for s in seg) / max(len(seg), 1)


# --- row 6: empty scene, player leaves and re-enters -----------------------------------------


def test_empty_scene_gives_no_events_but_cameras_and_no_commands():
    run = leave_return_run()
    first = run.truth_frame("player_appeared")
    early = [e for e in run.events if e.frame < first]
    assert {e.type for e in early} == {"camera_connected"}
    assert "tracked" not in run.tracking[:first]  # (while the background is learnt the state may be "lost")


def test_player_leaving_and_returning_gives_left_then_entered():
    run = leave_return_run()
    gone = run.truth_frame("player_left_volume")
    vanished = run.truth_frame("player_disappeared")
    back = [i for i in range(run.n_frames) if "player_appeared" in run.truth_events[i]][-1]  # the return
    inside = [i for i in range(run.n_frames) if "player_entered_volume" in run.truth_events[i]][-1]
    left = [e.frame for e in run.of("player_left") if gone - run.fps <= e.frame <= vanished + run.fps]
    entered = [e.frame for e in run.of("player_entered") if back <= e.frame <= inside + run.fps]
    assert left, [(e.frame, e.type) for e in run.events if e.type.startswith("player")]
    assert entered and entered[0] > left[0]
    # no player events while nobody is there
    assert not [e for e in run.events if e.type.startswith("player") and vanished + run.fps < e.frame < back]


def test_no_false_commands_around_leaving_and_returning():
    run = leave_return_run()
    assert false_commands(run) == []
    absent = np.flatnonzero(~run.present)
    assert not [e for e in run.of("command") if e.frame in set(absent.tolist())]


def test_player_is_reacquired_after_returning():
    run = leave_return_run()
    back = [i for i in range(run.n_frames) if "player_entered_volume" in run.truth_events[i]][-1]
    assert [e for e in run.of("tracking_acquired") if back - run.fps <= e.frame <= back + run.fps]
    assert tracked_fraction(run, back + int(run.fps), back + int(3 * run.fps)) >= 0.8


def test_command_fires_before_leaving():
    run = leave_return_run()
    gone = run.truth_frame("player_left_volume")
    assert "yes" in [e.name for e in run.of("command") if e.frame < gone]


def test_command_fires_after_the_player_returns():
    run = leave_return_run()
    back = [i for i in range(run.n_frames) if "player_entered_volume" in run.truth_events[i]][-1]
    assert "exit" in [e.name for e in run.of("command") if e.frame > back]


# --- row 4: a camera stops delivering and comes back ------------------------------------------


def _loss(run) -> tuple[int, int]:
    cam = run.camera_names[2]
    lost = run.of("camera_lost", name=cam)
    back = [e for e in run.of("camera_connected", name=cam) if e.frame > 0]
    assert len(lost) == 1 and len(back) == 1, [(e.frame, e.type) for e in run.events if "camera" in e.type]
    return lost[0].frame, back[0].frame


def test_camera_lost_and_connected_events_without_restart():
    run = leave_return_run()
    lost, back = _loss(run)
    assert lost < back
    assert back - lost >= int(1.0 * run.fps)  # it was away for the 1.6 s it delivered nothing
    assert run.tracking[-1] in ("tracked", "lost", "empty")  # the pad ran on to the end
    assert len(run.tracking) == run.n_frames


def test_tracking_continues_on_the_remaining_views():
    run = leave_return_run()
    lost, back = _loss(run)
    assert tracked_fraction(run, lost, back) >= 0.8
    # the bow held as the camera went may still fire "exit" (a true command); nothing false does
    assert not [f for f in false_commands(run) if lost <= f[0] <= back]


# --- row 7: a bystander at the edge ----------------------------------------------------------


def test_bystander_at_the_edge_does_not_disturb_tracking_or_fire_commands():
    run = bystander_lighting_run()
    a, b = run.truth_frame("bystander_entered"), run.truth_frame("bystander_left")
    assert tracked_fraction(run, a, b) >= 0.9 or all(s in ("tracked", "ambiguous") for s in run.tracking[a:b])
    assert not [e for e in run.of("command") if a <= e.frame <= b]
    assert not [e for e in run.events if e.type in ("player_left", "tracking_lost") and a <= e.frame <= b]


# --- row 8: a sudden lighting change ---------------------------------------------------------


def test_lighting_step_fires_no_false_commands():
    run = bystander_lighting_run()
    step = run.truth_frame("lighting_step")
    assert not [e for e in run.of("command") if step <= e.frame <= step + int(RECOVERY_S * run.fps)]
    assert false_commands(run) == []


def test_tracking_recovers_within_the_stated_time_after_a_lighting_step():
    run = bystander_lighting_run()
    step = run.truth_frame("lighting_step")
    a = step + int(RECOVERY_S * run.fps)
    assert tracked_fraction(run, a, min(run.n_frames, a + int(3 * run.fps))) >= 0.8
    assert "yes" in [e.name for e in run.of("command") if e.frame > step]
