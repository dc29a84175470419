"""Pose and command metrics for ``bodypad eval`` (CONVENTIONS §6), as pure functions.

- true pose per frame: the script's label for scripted motion; for real
  motion (no labels at all), the pose classifier applied to the true skeleton
  (:func:`bodypad.pipeline.interpret.classify_sequence`, with hysteresis);
- ``pose_agreement``: fraction of counted, labelled frames whose pipeline pose
  equals the true one (transition frames — label ``None`` — are left out; a
  frame the pipeline gives no pose counts as a disagreement);
- true commands: the grammar applied to the true pose sequence; a fired
  command matches a true one of the same name when it fires in
  ``[onset, onset + hold + 0.5 s]``; unmatched fired = false, unmatched
  true = missed; ``latency_s_median`` = fired − onset over matches;
  ``false_per_min`` per minute of counted frames;
- ``pose_angles_deg`` (beyond CONVENTIONS §6): the fitted skeleton's body-relative angles
  (:func:`bodypad.pipeline.interpret.pose_angles`, the ones the pose is read from) minus the true
  skeleton's, per angle over counted, tracked frames: ``bias`` (median signed error), ``mae`` (median
  absolute error) and ``p90`` (90th percentile of the absolute error), degrees. A true command whose
  pattern holds only a few degrees past a threshold cannot be reproduced by a fit whose angles are off
  by more than that (docs/fitting.md, *Changes of 2026-12-22*).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields
from typing import Any, Iterable, Sequence

import numpy as np

from bodypad.models.config.interpret import InterpretConfig
from bodypad.models.grammar import GrammarSpec
from bodypad.models.pose import Pose
from bodypad.pipeline.grammars import EPS_S, Observation, PatternGrammar, paper_grammar_spec

__all__ = [
    "TrueCommand", "pose_agreement", "true_commands", "fired_commands", "match_commands",
    "true_poses_of", "sequence_counts", "summarise", "MATCH_SLACK_S", "POSE_ANGLE_KEYS", "pose_angle_errors",
]

MATCH_SLACK_S = 0.5
"""A fired command may come up to hold + this after its true onset (CONVENTIONS §6)."""


def _angle_fields() -> list[tuple[int, str]]:
    from bodypad.pipeline.interpret import PoseAngles

    return [(k, f.name) for k, f in enumerate(fields(PoseAngles)) if not f.name.endswith("_lift")]  # lifts: metres


_ANGLE_FIELDS = _angle_fields()  # (position in PoseAngles, name) of the angles reported
POSE_ANGLE_KEYS: tuple[str, ...] = tuple(name for _, name in _ANGLE_FIELDS)
"""The angles ``pose_angles_deg`` reports, in :class:`bodypad.pipeline.interpret.PoseAngles` order."""

AZIMUTH_MAX_ELEVATION_DEG = 60.0
"""An arm's azimuth is compared only where the true arm is within this of horizontal (against gravity):
an arm hanging straight down has no horizontal direction to speak of."""


@dataclass(frozen=True)
class TrueCommand:
    """A command the grammar fires on the truth: name, onset (first frame its pattern held), hold, fire time (s)."""

    name: str
    onset: float
    hold_s: float
    fired: float


def pose_agreement(predicted: Sequence[Pose | None], truth: Sequence[Pose | None],
                   counted: Sequence[bool] | None = None) -> tuple[int, int]:
    """``(agreeing, labelled)`` frame counts; frames with no true label (transitions) or not counted are left out."""
    agree = total = 0
    for i, (p, t) in enumerate(zip(predicted, truth)):
        if t is None or (counted is not None and not counted[i]):
            continue
        total += 1
        agree += p == t
    return agree, total


def true_commands(poses: Sequence[Pose | None], times: Sequence[float], *,
                  grammar: GrammarSpec | None = None, config: InterpretConfig | None = None) -> list[TrueCommand]:
    """The commands ``grammar`` (default: the paper's) fires on a pose sequence, with their onsets."""
    spec = grammar or paper_grammar_spec()
    cfg = config or InterpretConfig()
    g = PatternGrammar(spec, cfg)
    holds = {r.name: (cfg.hold_s if r.hold_s is None else r.hold_s) for r in spec.commands}
    out = []
    for i, (p, t) in enumerate(zip(poses, times)):
        onsets = None
        fired = g.update(Observation(frame=i, t=float(t), tracked=p is not None, joints=None, pose=p))
        if fired:
            onsets = g.onsets()
        for ev in fired:
            out.append(TrueCommand(ev.name, float(onsets[ev.name]), holds[ev.name], float(t)))  # type: ignore[index, arg-type]
    return out


def fired_commands(events_per_frame: Iterable[Iterable[Any]]) -> list[tuple[str, float]]:
    """``(name, t)`` of every command event, in order, from per-frame event lists."""
    return [(ev.name, float(ev.t)) for evs in events_per_frame for ev in evs if getattr(ev, "type", None) == "command"]


def match_commands(fired: Sequence[tuple[str, float]], truth: Sequence[TrueCommand], *,
                   slack_s: float = MATCH_SLACK_S) -> dict[str, Any]:
    """Match fired commands to true ones (same name, ``onset <= t <= onset + hold + slack``), greedily in time order.

    :return: ``{"matched": n, "false": n, "missed": n, "latencies_s": [...]}``.
    """
    used = [False] * len(truth)
    matched, false, lat = 0, 0, []
    for name, t in sorted(fired, key=lambda x: x[1]):
        for k, tc in enumerate(truth):
            if used[k] or tc.name != name:
                continue
            if tc.onset - EPS_S <= t <= tc.onset + tc.hold_s + slack_s + EPS_S:
                used[k] = True
                matched += 1
                lat.append(t - tc.onset)
                break
        else:
            false += 1
    return {"matched": matched, "false": false, "missed": used.count(False), "latencies_s": lat}


def true_poses_of(record: Any, config: InterpretConfig | None = None) -> list[Pose | None]:
    """The true pose per frame of an eval record: script labels, or (no labels at all: real motion) the classifier on the true skeleton."""
    labels = [getattr(t, "pose", None) for t in record.truths]
    if any(p is not None for p in labels):
        return labels
    from bodypad.pipeline.interpret import poses_of

    joints = [None if not getattr(t, "player_present", True) else np.asarray(t.joints, dtype=float) for t in record.truths]
    return poses_of(joints, config)


def sequence_counts(record: Any, counted: Sequence[bool], *, grammar: GrammarSpec | None = None,
                    config: InterpretConfig | None = None) -> dict[str, Any]:
    """Raw counts of one eval record (see :func:`summarise`)."""
    truth = true_poses_of(record, config)
    truth = [p if c else None for p, c in zip(truth, counted)]
    agree, labelled = pose_agreement(record.poses, truth)
    times = [float(t.t) for t in record.truths]
    tc = true_commands(truth, times, grammar=grammar, config=config)
    m = match_commands(fired_commands(record.events), tc)
    minutes = sum(bool(c) for c in counted) / float(record.fps) / 60.0
    return {"agree": agree, "labelled": labelled, "true": len(tc), "minutes": minutes, **m}


def _rates(c: dict[str, Any]) -> dict[str, Any]:
    fired = c["matched"] + c["false"]
    return {
        "precision": c["matched"] / fired if fired else 1.0,
        "recall": c["matched"] / c["true"] if c["true"] else 1.0,
        "false_per_min": c["false"] / c["minutes"] if c["minutes"] > 0 else 0.0,
        "latency_s_median": float(np.median(c["latencies_s"])) if c["latencies_s"] else 0.0,
        "true": c["true"], "fired": fired, "matched": c["matched"], "false": c["false"], "missed": c["missed"],
    }


def pose_angle_errors(records: Sequence[Any], counted: Sequence[Sequence[bool]]) -> dict[str, Any]:
    """``{"frames": n, angle: {"bias", "mae", "p90", "frames"}, …}``: fitted minus true pose angles, degrees (module doc).

    Frames count when counted, tracked and both skeletons give angles; an arm's azimuth only where the true
    arm is within :data:`AZIMUTH_MAX_ELEVATION_DEG` of horizontal. An angle with no frame is left out.
    """
    from bodypad.pipeline.interpret import pose_angles

    diffs: list[tuple[float, ...]] = []
    trues: list[tuple[float, ...]] = []
    for rec, cnt in zip(records, counted):
        for i, c in enumerate(cnt):
            if not c or not rec.tracked[i] or rec.joints[i] is None:
                continue
            a, b = pose_angles(rec.joints[i]), pose_angles(np.asarray(rec.truths[i].joints, dtype=float))
            if a is None or b is None:
                continue
            fa, fb = astuple(a), astuple(b)
            diffs.append(tuple(fa[k] - fb[k] for k, _ in _ANGLE_FIELDS))
            trues.append(tuple(fb[k] for k, _ in _ANGLE_FIELDS))
    out: dict[str, Any] = {"frames": len(diffs)}
    if not diffs:
        return out
    d, t = np.array(diffs), np.array(trues)
    for k, name in enumerate(POSE_ANGLE_KEYS):
        m = np.ones(len(d), bool)
        if name.endswith("_arm_azimuth"):
            m = np.abs(t[:, POSE_ANGLE_KEYS.index(name.replace("_azimuth", "_elev_world"))]) <= AZIMUTH_MAX_ELEVATION_DEG
        if not m.any():
            continue
        x = d[m, k]
        out[name] = {"bias": float(np.median(x)), "mae": float(np.median(np.abs(x))),
                     "p90": float(np.percentile(np.abs(x), 90)), "frames": int(m.sum())}
    return out


def summarise(records: Sequence[Any], counted: Sequence[Sequence[bool]], *, grammar: GrammarSpec | None = None,
              config: InterpretConfig | None = None) -> dict[str, Any]:
    """``{"pose_agreement": frac, "commands": {...}, "pose_angles_deg": {...}}`` over eval records
    (``bodypad.harness.eval.SequenceRecord``; ``pose_angles_deg`` only when they carry fitted joints).

    ``counted[r][i]``: frame i of record r is counted (player wholly in the volume).
    """
    tot = {"agree": 0, "labelled": 0, "true": 0, "minutes": 0.0, "matched": 0, "false": 0, "missed": 0,
           "latencies_s": []}
    for r, c in zip(records, counted):
        s = sequence_counts(r, c, grammar=grammar, config=config)
        for k in tot:
            tot[k] = tot[k] + s[k]
    out = {
        "pose_agreement": tot["agree"] / tot["labelled"] if tot["labelled"] else 0.0,
        "commands": _rates(tot),
    }
    if all(hasattr(r, "joints") and hasattr(r, "tracked") for r in records):
        out["pose_angles_deg"] = pose_angle_errors(records, counted)
    return out
