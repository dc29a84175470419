"""The synthetic ground-truth world: a rig, a room, three subjects, scripted and real motion, scenarios.

>>> from bodypad.synthetic import World
>>> world = World("woman", motion="commands", seconds=4.0)    # doctest: +SKIP
>>> images, truth = world.render(60)                           # doctest: +SKIP

See docs/synthetic.md. The pipeline only ever sees :meth:`World.frame`
images (or the ``synthetic://`` backend); :meth:`World.truth` is for eval
and tests.
"""

from __future__ import annotations

import time

from bodypad.synthetic.actor import PART_NAMES, Actor
from bodypad.synthetic.motion import KEY_POSE_NAMES, Phase
from bodypad.synthetic.rig import make_rig
from bodypad.synthetic.scenarios import SCENARIO_NAMES
from bodypad.synthetic.scripts import SCRIPT_NAMES, make_script
from bodypad.synthetic.subjects import SUBJECT_NAMES, SUBJECTS, Subject, get_subject
from bodypad.synthetic.world import PLAY_VOLUME, Truth, World

__all__ = [
    "World", "Truth", "Phase", "PLAY_VOLUME", "make_rig", "make_script", "Actor", "Subject", "SUBJECTS",
    "SUBJECT_NAMES", "SCRIPT_NAMES", "KEY_POSE_NAMES", "SCENARIO_NAMES", "PART_NAMES", "get_subject",
    "render_rate",
]


def render_rate(n: int = 50, *, cameras: int = 4, size: tuple[int, int] = (640, 480), cpu: bool = False) -> float:
    """Frame sets rendered per second (images only, player in view, after a warm-up), for ``bodypad bench``.

    Wall-clock by default; ``cpu=True`` divides by this process's CPU time
    instead (the rate on one free core — the machine may be shared).
    """
    world = World("man", motion="session", cameras=cameras, size=size, seed=0, seconds=(n + 70) / 25.0)
    start = 60  # past the empty start: the player is in view
    for i in range(start - 3, start):
        world.frame(i)
    clock = time.process_time if cpu else time.perf_counter
    t0 = clock()
    for i in range(start, start + n):
        world.frame(i)
    return n / max(clock() - t0, 1e-9)
