"""Row 7 (second half): two people inside the play volume (scenario ``intruder``), through a real pad.

The player stands in the middle of the volume; a second person walks
through it 0.75 m from the centre (and, in the camera views, in front of and
behind the player), then leaves; afterwards the player makes a Y-pose.
Documented behaviour (docs/troubleshooting.md): the pad keeps tracking the
player — the one nearest the centre, or the one the track already follows —
or reports ``"ambiguous"`` while the two cannot be told apart; it never fits
the other person, never crashes and fires no command for either.
"""

from __future__ import annotations

import numpy as np
import pytest

from .scenes import intruder_run
from .test_scenarios import false_commands

pytestmark = pytest.mark.slow


def _window(run) -> tuple[int, int]:
    return run.truth_frame("intruder_appeared"), run.truth_frame("intruder_disappeared")


def test_two_people_in_the_volume_do_not_crash_the_pad_or_fire_commands():
    run = intruder_run()
    a, b = _window(run)
    assert len(run.tracking) == run.n_frames  # every frame processed, no crash
    assert not [e for e in run.of("command") if a <= e.frame <= b]
    assert false_commands(run) == []


def test_the_tracked_skeleton_is_the_player_not_the_other_person():
    run = intruder_run()
    a, b = _window(run)
    tracked = [i for i in range(a, b) if run.tracking[i] == "tracked"]
    assert tracked, run.tracking[a:b]
    for i in tracked:
        to_player = float(np.linalg.norm(run.pelvis[i, :2] - run.truth_pelvis[i, :2]))
        to_other = float(np.linalg.norm(run.pelvis[i, :2] - run.other_pelvis[i, :2]))
        assert to_player < 0.25 and to_player < to_other, (i, to_player, to_other)


def test_while_the_two_cannot_be_told_apart_the_state_says_so():
    run = intruder_run()
    a, b = _window(run)
    states = set(run.tracking[a:b])
    assert states <= {"tracked", "ambiguous", "lost", "empty"}, states
    # whenever the pad is not sure, it is "ambiguous" — not a skeleton of somebody else
    assert "ambiguous" in states


def test_the_player_is_tracked_again_and_commands_work_after_the_other_person_left():
    run = intruder_run()
    _, b = _window(run)
    assert sum(s == "tracked" for s in run.tracking[b:b + int(2 * run.fps)]) >= 0.8 * 2 * run.fps
    assert "yes" in [e.name for e in run.of("command") if e.frame > b]


def test_the_player_standing_still_is_never_reported_left():
    run = intruder_run()
    a, b = _window(run)
    assert not [e for e in run.events if e.type == "player_left" and a <= e.frame <= b + run.fps]
