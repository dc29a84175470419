"""Fit metrics for ``bodypad eval`` (CONVENTIONS §6): MPJPE, per-joint error, the fit table,
tracked fraction and re-acquisition time; and :func:`bench_fit` for ``bodypad bench``.

Pure functions on arrays and on the eval harness's sequence records
(``record.truths[i]`` with ``.joints`` (15, 3), ``.radii`` (15,), ``.t``,
``.in_volume``, ``.player_present``, ``.camera_dark``; ``record.joints[i]``
(15, 3) or None; ``record.tracked[i]`` bool).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from bodypad.models.skeleton import BONE_GROUPS, BONES, JOINT_INDEX, JOINT_NAMES

__all__ = [
    "MIN_RADIUS_M", "REACQUIRE_WITHIN_M", "joint_errors", "bone_grades", "fit_table", "summarise",
    "reacquisition", "bench_fit",
]

MIN_RADIUS_M = 0.04
"""Floor of the fit table's per-end radius r, metres (CONVENTIONS §6)."""
REACQUIRE_WITHIN_M = 0.06
"""Re-acquired = tracked with every point within this of the truth, metres."""

GOOD, FAIR, POOR = 0, 1, 2
_BONE_ENDS = np.array([[JOINT_INDEX[a], JOINT_INDEX[b]] for a, b in BONES.values()])


def joint_errors(pred: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(15,) Euclidean error per point, metres, of (15, 3) ``pred`` against (15, 3) ``truth``."""
    return np.linalg.norm(np.asarray(pred, float) - np.asarray(truth, float), axis=-1)


def bone_grades(pred: np.ndarray | None, truth: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(10,) grade per bone of BONES (0 good, 1 fair, 2 poor); ``pred`` None (untracked) → all poor.

    For each end r = max(true part radius there, 4 cm): good = both ends
    within r of the true ends; fair = both within 2r; poor otherwise.
    """
    if pred is None or not np.all(np.isfinite(pred)):
        return np.full(len(BONES), POOR)
    err = joint_errors(pred, truth)
    r = np.maximum(np.asarray(radii, float), MIN_RADIUS_M)
    e, rr = err[_BONE_ENDS], r[_BONE_ENDS]  # (10, 2)
    out = np.full(len(BONES), POOR)
    out[np.all(e <= 2 * rr, axis=1)] = FAIR
    out[np.all(e <= rr, axis=1)] = GOOD
    return out


def fit_table(grades: np.ndarray) -> dict[str, dict[str, float]]:
    """Good / fair / poor fractions per bone group from (N, 10) grades (N frames)."""
    names = list(BONES)
    g = np.asarray(grades).reshape(-1, len(names))
    out = {}
    for group, bones in BONE_GROUPS.items():
        cols = g[:, [names.index(b) for b in bones]].ravel()
        n = max(len(cols), 1)
        out[group] = {"good": float(np.sum(cols == GOOD) / n), "fair": float(np.sum(cols == FAIR) / n),
                      "poor": float(np.sum(cols == POOR) / n)}
    return out


def reacquisition(truths: Sequence[Any], joints: Sequence[np.ndarray | None], tracked: Sequence[bool],
                  counted: Sequence[bool], *, within_m: float = REACQUIRE_WITHIN_M) -> list[float]:
    """Seconds from each return of the player (re-entry, or silhouettes back after dark/empty frames)
    until the track is back: tracked with every point within ``within_m`` of the truth.

    An outage is a run of frames that are not counted (player out of the
    volume or absent) or in which a camera is dark (its silhouette empty,
    so the hull is gone), after the first counted frame. ``inf`` when the track never came back before the next
    outage or the end.
    """
    n = len(truths)
    dark = [bool(any(getattr(t, "camera_dark", ()) or ())) for t in truths]
    ok_in = [bool(c) and not d for c, d in zip(counted, dark)]
    out = []
    seen = False
    i = 0
    while i < n:
        if ok_in[i]:
            seen = True
            i += 1
            continue
        if not seen:
            i += 1
            continue
        while i < n and not ok_in[i]:
            i += 1
        if i >= n:
            break
        t0 = truths[i].t
        got = float("inf")
        while i < n and ok_in[i]:
            p = joints[i]
            if tracked[i] and p is not None and np.all(joint_errors(p, truths[i].joints) <= within_m):
                got = float(truths[i].t - t0)
                break
            i += 1
        out.append(got)
        while i < n and ok_in[i]:
            i += 1
    return out


def summarise(records: Sequence[Any], counted: Sequence[Sequence[bool]]) -> dict[str, Any]:
    """The fit keys of ``bodypad eval`` over several sequence records.

    Returns ``mpjpe_m``, ``per_joint_m`` (name → metres), ``fit_table``,
    ``tracked_fraction`` and ``reacquisition`` (``events``, ``median_s``,
    ``max_s``, ``within_1s`` fraction), all over counted frames.
    """
    errs, grades, n_counted, n_tracked = [], [], 0, 0
    reacq: list[float] = []
    for rec, cnt in zip(records, counted):
        for i, c in enumerate(cnt):
            if not c:
                continue
            n_counted += 1
            tr = rec.truths[i]
            p = rec.joints[i] if rec.tracked[i] else None
            if p is not None and np.all(np.isfinite(p)):
                n_tracked += 1
                errs.append(joint_errors(p, tr.joints))
            else:
                p = None
            grades.append(bone_grades(p, tr.joints, tr.radii))
        reacq += reacquisition(rec.truths, rec.joints, rec.tracked, cnt)
    e = np.array(errs).reshape(-1, len(JOINT_NAMES))
    out: dict[str, Any] = {
        "mpjpe_m": float(e.mean()) if len(e) else float("nan"),
        "per_joint_m": {n: (float(e[:, k].mean()) if len(e) else float("nan")) for k, n in enumerate(JOINT_NAMES)},
        "fit_table": fit_table(np.array(grades).reshape(-1, len(BONES))),
        "tracked_fraction": float(n_tracked / n_counted) if n_counted else float("nan"),
    }
    fin = [x for x in reacq if np.isfinite(x)]
    out["reacquisition"] = {
        "events": len(reacq),
        "median_s": float(np.median(reacq)) if reacq else float("nan"),
        "max_s": float(max(reacq)) if reacq else float("nan"),
        "within_1s": float(np.mean([x <= 1.0 for x in reacq])) if reacq else float("nan"),
        "never": len(reacq) - len(fin),
    }
    return out


def bench_fit(*, subject: str = "man", motion: Any = "session", frames: int = 100, voxel_m: float = 0.02,
              cameras: int = 4, start: int = 0) -> float:
    """Median milliseconds of ``Tracker.update`` per frame on hulls carved from the world's true masks.

    The hulls are carved first (not timed); the tracker then runs over them
    in order, twice over the first frames to warm up.
    """
    import time

    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.carve import Carver
    from bodypad.pipeline.fit import Tracker
    from bodypad.synthetic import World

    world = World(subject=subject, motion=motion, cameras=cameras)
    lo, hi = world.play_volume
    config = PadConfig.model_validate({"carve": {"voxel_m": voxel_m}})
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=voxel_m)
    carver = Carver(world.cameras, grid, config.carve)
    idx = [i for i in range(start, world.n_frames) if world.truth(i).player_present][:frames]
    hulls = [(world.truth(i).t, carver.carve(world.truth(i).player_masks)) for i in idx]
    tracker = Tracker(config.fit, grid, cameras=world.cameras)
    for t, h in hulls[:5]:
        tracker.update(h, t)
    tracker.reset()
    times = []
    for t, h in hulls:
        t0 = time.perf_counter()
        tracker.update(h, t)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)
