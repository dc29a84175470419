"""Skeleton → pose 5-tuple → commands (METHOD §6, CONVENTIONS §3).

The pose is judged relative to the body, in a frame built from the skeleton
each frame (see :mod:`bodypad.models.config.interpret` for the angles and
docs/grammars.md for pictures):

- :func:`pose_angles` — the continuous angles (degrees) the values come from;
- :func:`classify_pose` — stateless: one skeleton → :class:`Pose`, optionally
  biased towards a previous pose (that bias is the hysteresis);
- :class:`PoseClassifier` — the stateful form with hysteresis, one per player;
- :func:`classify_sequence` — a whole (F, 15, 3) sequence with hysteresis
  (what ``bodypad eval`` applies to the true skeleton of real motion);
- :class:`Interpreter` — pose classifier + grammars for one pad: per frame,
  the pose, a ``pose_changed`` event when it changes, and fired commands.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Iterable, Sequence

import numpy as np

from bodypad.models.config.interpret import InterpretConfig
from bodypad.models.events import BaseEvent, PoseChangedEvent
from bodypad.models.pose import Pose
from bodypad.models.skeleton import JOINT_INDEX
from bodypad.pipeline.grammars import EPS_S, CommandEngine, Grammar, Observation

__all__ = [
    "PoseAngles", "pose_angles", "classify_pose", "classify_angles", "PoseClassifier",
    "classify_sequence", "poses_of", "Interpreter", "make_interpreter",
]

log = logging.getLogger(__name__)

_J = JOINT_INDEX
_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class PoseAngles:
    """The angles a pose is read from, degrees.

    Arms (trunk frame): ``*_arm_elev`` elevation of shoulder→hand above the
    trunk's horizontal plane (+90 straight up along the spine, -90 along the
    body down); ``*_arm_elev_world`` the same against gravity;
    ``*_arm_azimuth`` angle of its horizontal part from straight out sideways
    (0 out sideways, 90 forward or back, 180 across the body).
    Legs (gravity frame, body's facing): ``*_leg_flex`` thigh swung forward of
    hanging vertical; ``*_leg_abd`` swung out of the sagittal plane, sideways; ``*_leg_lift`` the
    foot's height above the other foot, metres (not degrees).
    Torso: ``torso_lean`` spine leaning forward of vertical.
    """

    left_arm_elev: float
    left_arm_elev_world: float
    left_arm_azimuth: float
    right_arm_elev: float
    right_arm_elev_world: float
    right_arm_azimuth: float
    left_leg_flex: float
    left_leg_abd: float
    right_leg_flex: float
    right_leg_abd: float
    torso_lean: float
    left_leg_lift: float = 0.0
    right_leg_lift: float = 0.0


def _unit(v: np.ndarray) -> np.ndarray | None:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 and math.isfinite(n) else None


def _deg(x: float) -> float:
    return math.degrees(x)


def pose_angles(joints: np.ndarray) -> PoseAngles | None:
    """The body-relative angles of one skeleton.

    :param joints: (15, 3) float, metres, world (z up), JOINT_NAMES order.
    :return: the angles, or ``None`` when the skeleton is missing, non-finite
        or degenerate (no left-right axis, no spine).
    """
    j = np.asarray(joints, dtype=np.float64)
    if j.shape != (15, 3) or not np.all(np.isfinite(j)):
        return None
    lat = (j[_J["left_shoulder"]] - j[_J["right_shoulder"]]) + (j[_J["left_hip"]] - j[_J["right_hip"]])
    spine = _unit(j[_J["neck"]] - j[_J["pelvis"]])
    lat_h = _unit(lat - _Z * lat[2])  # lateral axis in the floor plane
    if spine is None or lat_h is None:
        return None
    fwd_h = np.cross(lat_h, _Z)  # facing direction in the floor plane
    # trunk frame: up = spine, lateral orthogonalised to it, forward = lateral × up
    lat_t = _unit(lat - spine * float(lat @ spine))
    if lat_t is None:
        return None
    fwd_t = np.cross(lat_t, spine)

    def arm(side: str, sign: float) -> tuple[float, float, float]:
        sh = j[_J[f"{side}_shoulder"]]
        d = _unit(j[_J[f"{side}_hand"]] - sh)
        if d is None:
            d = _unit(j[_J[f"{side}_elbow"]] - sh)
        if d is None:
            return -90.0, -90.0, 0.0
        elev = _deg(math.asin(max(-1.0, min(1.0, float(d @ spine)))))
        elev_w = _deg(math.asin(max(-1.0, min(1.0, float(d @ _Z)))))
        az = _deg(math.atan2(abs(float(d @ fwd_t)), sign * float(d @ lat_t)))
        return elev, elev_w, az

    def leg(side: str, sign: float) -> tuple[float, float]:
        t = _unit(j[_J[f"{side}_knee"]] - j[_J[f"{side}_hip"]])
        if t is None:
            return 0.0, 0.0
        flex = _deg(math.atan2(float(t @ fwd_h), -float(t @ _Z)))
        # out of the sagittal plane (not atan2 against the vertical: a thigh raised forward to
        # horizontal has almost no vertical part, and a little toe-out would read as a side swing)
        abd = _deg(math.asin(max(-1.0, min(1.0, sign * float(t @ lat_h)))))
        return flex, abd

    la, ra = arm("left", 1.0), arm("right", -1.0)
    ll, rl = leg("left", 1.0), leg("right", -1.0)
    lean = _deg(math.atan2(float(spine @ fwd_h), float(spine @ _Z)))
    lift = float(j[_J["left_foot"], 2] - j[_J["right_foot"], 2])
    return PoseAngles(*la, *ra, *ll, *rl, lean, lift, -lift)


def _above(x: float, th: float, was: bool | None, margin: float) -> bool:
    """``x > th`` with hysteresis: easier to stay on the side ``was`` says we were on."""
    if was is None:
        return x > th
    return x > (th - margin if was else th + margin)


@lru_cache(maxsize=None)
def _pose(ll: str, rl: str, la: str, ra: str, torso: str) -> Pose:
    return Pose(left_leg=ll, right_leg=rl, left_arm=la, right_arm=ra, torso=torso)  # type: ignore[arg-type]


def _arm_value(elev: float, elev_w: float, az: float, prev: str | None, c: InterpretConfig) -> str:
    m = c.hysteresis_deg
    was = (lambda v: None if prev is None else prev == v)
    if _above(elev, c.arm_up_deg, was("up"), m):
        return "up"
    if _above(-elev_w, -c.arm_down_gravity_deg, was("down"), m):
        return "down"  # hanging under gravity, whatever the trunk does
    if _above(elev, c.arm_side_deg, was("side"), m) and _above(-az, -c.arm_side_azimuth_deg, was("side"), m):
        return "side"
    return "down"


def _leg_value(flex: float, abd: float, lift: float, prev: str | None, c: InterpretConfig) -> str:
    m = c.hysteresis_deg
    was = (lambda v: None if prev is None else prev == v)
    if c.leg_lift_m is not None and not _above(lift, c.leg_lift_m, None if prev is None else prev != "down",
                                               c.hysteresis_lift_m):
        return "down"  # standing on it: a crouch or a wide stance keeps both feet down
    up = _above(flex, c.leg_up_deg, was("up"), m)
    side = _above(abd, c.leg_side_deg, was("side"), m)
    if up and side:  # both: the one crossed by more (relative to its threshold)
        return "up" if flex / c.leg_up_deg >= abd / c.leg_side_deg else "side"
    return "up" if up else "side" if side else "down"


def classify_angles(a: PoseAngles, config: InterpretConfig | None = None, *, previous: Pose | None = None) -> Pose:
    """The pose from its angles (see :func:`classify_pose`)."""
    c = config or InterpretConfig()
    p = previous
    torso_was = None if p is None else p.torso == "forward"
    return _pose(
        _leg_value(a.left_leg_flex, a.left_leg_abd, a.left_leg_lift, p and p.left_leg, c),
        _leg_value(a.right_leg_flex, a.right_leg_abd, a.right_leg_lift, p and p.right_leg, c),
        _arm_value(a.left_arm_elev, a.left_arm_elev_world, a.left_arm_azimuth, p and p.left_arm, c),
        _arm_value(a.right_arm_elev, a.right_arm_elev_world, a.right_arm_azimuth, p and p.right_arm, c),
        "forward" if _above(a.torso_lean, c.torso_forward_deg, torso_was, c.hysteresis_deg) else "up",
    )


def classify_pose(
    joints: np.ndarray, config: InterpretConfig | None = None, *, previous: Pose | None = None
) -> Pose | None:
    """The pose 5-tuple of one skeleton, relative to the body.

    Stateless: with ``previous=None`` every boundary is the plain threshold;
    given the previous frame's pose, each limb must cross its boundary by
    ``config.hysteresis_deg`` to change value.

    :param joints: (15, 3) float, metres, world (z up), JOINT_NAMES order.
    :return: the pose, or ``None`` when the skeleton is missing or degenerate.

    >>> from bodypad.synthetic import World            # doctest: +SKIP
    >>> classify_pose(World(motion=["ypose"]).truth_joints()[-1])  # doctest: +SKIP
    Pose(left_leg='down', right_leg='down', left_arm='up', right_arm='up', torso='up')
    """
    a = pose_angles(joints)
    return None if a is None else classify_angles(a, config, previous=previous)


class PoseClassifier:
    """Pose of one player, frame after frame, with hysteresis.

    ``classify(joints)`` → :class:`Pose` (``None`` while the skeleton is
    missing; the memory survives short gaps so a lost frame does not reset
    the hysteresis).
    """

    def __init__(self, config: InterpretConfig | None = None) -> None:
        self.config = config or InterpretConfig()
        self.pose: Pose | None = None

    def classify(self, joints: np.ndarray | None) -> Pose | None:
        """:param joints: (15, 3) metres, world; or ``None`` when not tracked."""
        if joints is None:
            return None
        pose = classify_pose(joints, self.config, previous=self.pose)
        if pose is not None:
            self.pose = pose
        return pose

    def reset(self) -> None:
        self.pose = None


def classify_sequence(joints: np.ndarray, config: InterpretConfig | None = None) -> list[Pose | None]:
    """Poses of a (F, 15, 3) skeleton sequence (metres, world), with hysteresis, frame by frame."""
    clf = PoseClassifier(config)
    return [clf.classify(j) for j in np.asarray(joints, dtype=np.float64)]


class Interpreter:
    """Pose classifier + command grammars for one pad (or one ``bodypad track`` run).

    ``step(frame, t, joints)`` → ``(pose, events)`` where events are a
    :class:`PoseChangedEvent` when the pose changed and the commands fired.
    A code grammar that raises is disabled and reported (``plugin_disabled``).
    """

    def __init__(self, config: InterpretConfig | None = None, grammars: Iterable[Grammar] = ()) -> None:
        self.config = config or InterpretConfig()
        self.classifier = PoseClassifier(self.config)
        self.engine = CommandEngine(list(grammars), history_s=self.config.history_s)
        self._last: Pose | None = None
        self._tracked_since: float | None = None  # time the current run of tracked frames began
        self._untracked_since: float | None = None
        self._views: int | None = None
        self._views_changed = False
        self._views_changed_t: float | None = None

    def note_views(self, n_views: int, n_cameras: int) -> None:
        """The pipeline's report of how many of ``n_cameras`` carved this frame's hull (before :meth:`update`).

        A change (a camera dropped out or came back) changes the hull's shape:
        commands are held for ``settle_s`` from the next frame.
        """
        if self._views is not None and n_views != self._views:
            self._views_changed = True
        self._views = int(n_views)

    def settling(self, t: float) -> bool:
        """True while commands are held: within ``settle_s`` of (re)acquisition or of a camera change."""
        s = self.config.settle_s - EPS_S
        if self._tracked_since is not None and t - self._tracked_since < s:
            return True
        return self._views_changed_t is not None and t - self._views_changed_t < s

    @property
    def grammars(self) -> list[Grammar]:
        return self.engine.grammars

    def step(self, frame: int, t: float, joints: np.ndarray | None, *, tracked: bool = True,
             pose: Pose | None = None) -> tuple[Pose | None, list[BaseEvent]]:
        """One frame.

        :param joints: (15, 3) metres, world, or ``None`` when not tracked.
        :param pose: a pose already classified upstream (skips the classifier).
        """
        if not tracked:
            joints = None
        if joints is None and pose is None:
            if self._untracked_since is None:
                self._untracked_since = t
            elif t - self._untracked_since >= self.config.settle_s - EPS_S:
                self.classifier.reset()  # a long gap: the next player starts without the old pose's bias
            self._tracked_since = None
        else:
            self._untracked_since = None
            if self._tracked_since is None:
                self._tracked_since = t
        if self._views_changed:
            self._views_changed, self._views_changed_t = False, t
        if pose is None and joints is not None:
            pose = self.classifier.classify(joints)
        events: list[BaseEvent] = []
        if pose is not None and pose != self._last:
            events.append(PoseChangedEvent(t=t, frame=frame, pose=pose, previous=self._last))
            self._last = pose
        if (joints is not None or pose is not None) and self.settling(t):
            # the fit is settling: grammars see an untracked frame, so no hold can start (docs/troubleshooting.md)
            obs = Observation(frame=frame, t=t, tracked=False, joints=None, pose=None)
        else:
            obs = Observation(frame=frame, t=t, tracked=joints is not None, joints=joints, pose=pose)
        events.extend(self.engine.step(obs))
        return pose, events

    def update(self, fit: Any, t: float, frame: int) -> tuple[Pose | None, list[BaseEvent]]:
        """The pipeline's interface: one :class:`bodypad.pipeline.types.FitResult` → ``(pose, events)``."""
        tracked = fit is not None and bool(fit.tracked)
        return self.step(frame, t, np.asarray(fit.joints, dtype=np.float64) if tracked else None, tracked=tracked)

    def reset(self) -> None:
        self.classifier.reset()
        self.engine.reset()
        self._last = None
        self._tracked_since = self._untracked_since = self._views_changed_t = None
        self._views, self._views_changed = None, False


def make_interpreter(*, config: Any = None, registry: Any = None, grammar: Any = None) -> Interpreter:
    """An :class:`Interpreter` with the grammars ``grammar`` names (see
    :func:`bodypad.pipeline.grammars.resolve_grammars`); ``config`` is a
    :class:`PadConfig` or an :class:`InterpretConfig`."""
    from bodypad.pipeline.grammars import resolve_grammars

    cfg = getattr(config, "interpret", config) or InterpretConfig()
    if registry is None and grammar is None:
        from bodypad.plugins import make_plugin_manager

        registry = make_plugin_manager()
    return Interpreter(cfg, resolve_grammars(grammar, registry=registry, config=cfg))


def poses_of(joints_seq: Sequence[np.ndarray | None], config: InterpretConfig | None = None) -> list[Pose | None]:
    """Like :func:`classify_sequence` but accepts ``None`` entries (untracked frames)."""
    clf = PoseClassifier(config)
    return [None if j is None else clf.classify(j) for j in joints_seq]
