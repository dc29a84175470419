"""``bodypad track`` output against a reference .trc (e.g. Pose2Sim's triangulation of its demo).

Pure functions. Conventions of the Pose2Sim demo (shared/data/README.md):
the .trc is OpenSim Y-up, metres; the calibration's z-up world is
``[Z, X, Y]`` of its columns; row ``Frame# 1`` is video frame 0. bodypad's
hand is the wrist and its foot the ankle.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from bodypad.errors import BodypadInputError

__all__ = ["TRC_NAMES", "COMPARED", "read_trc", "read_track", "compare_to_trc", "check_markers", "format_comparison",
           "parse_axes"]

TRC_NAMES: dict[str, str] = {
    "left_shoulder": "LShoulder", "right_shoulder": "RShoulder",
    "left_elbow": "LElbow", "right_elbow": "RElbow",
    "left_hand": "LWrist", "right_hand": "RWrist",
    "left_hip": "LHip", "right_hip": "RHip",
    "left_knee": "LKnee", "right_knee": "RKnee",
    "left_foot": "LAnkle", "right_foot": "RAnkle",
    "neck": "Neck", "head": "Head",
}
"""bodypad point → .trc marker (hand ↔ wrist, foot ↔ ankle)."""

COMPARED: tuple[str, ...] = tuple(n for n in TRC_NAMES if n not in ("neck", "head"))
"""The points of the acceptance measure: shoulders, elbows, hands, hips, knees, feet."""


def read_trc(path: Path, *, axes: Sequence[int] = (2, 0, 1)) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read a .trc file.

    :param axes: which trc column becomes world x, y, z (default ``[Z, X, Y]``: Y-up → z-up).
    :return: ``(frame0, markers)``: ``frame0`` (F,) int video frame index of each row
        (``Frame# - 1``), ``markers`` name → (F, 3) float64 metres (NaN where blank).
    :raises BodypadInputError: a missing or unreadable file, too short for a .trc, or a cell that is not a
        number (naming the file and the line).
    """
    path = Path(path)
    _check_axes(tuple(axes), "axes")
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise BodypadInputError(f"cannot read the .trc file ({exc.strerror or exc})", file=path) from None
    if len(lines) < 6:
        raise BodypadInputError("too short for a .trc file", file=path, expected="5 header lines and data rows",
                                got=f"{len(lines)} lines")
    names = [n for n in lines[3].split("\t")[2:] if n.strip()]
    if not names:
        raise BodypadInputError("no marker names on the .trc file's fourth line", file=path,
                                expected="Frame#, Time, then marker names", got=lines[3][:80])
    frames, rows = [], []
    for k, ln in enumerate(lines[5:], start=6):
        cells = ln.split("\t")
        if len(cells) < 2 or not cells[0].strip():
            continue
        cell = cells[0]
        try:
            frame = int(float(cell)) - 1
            vals = []
            for cell in cells[2:2 + 3 * len(names)]:
                vals.append(float(cell) if cell.strip() else np.nan)
        except (ValueError, OverflowError):   # OverflowError: a frame number of inf
            raise BodypadInputError("a .trc cell is not a number", file=path, field=f"line {k}",
                                    expected="numbers (or blank)", got=cell[:40]) from None
        frames.append(frame)
        vals += [np.nan] * (3 * len(names) - len(vals))
        rows.append(vals)
    if not rows:
        raise BodypadInputError("no data rows in the .trc file", file=path)
    data = np.asarray(rows, dtype=np.float64).reshape(len(rows), len(names), 3)[:, :, list(axes)]
    return np.asarray(frames, dtype=int), {n: data[:, i] for i, n in enumerate(names)}


def parse_axes(text: str) -> tuple[int, int, int]:
    """``"2,0,1"`` → (2, 0, 1): which .trc column becomes world x, y, z (:func:`read_trc`)."""
    try:
        axes = tuple(int(a) for a in text.split(","))
    except ValueError:
        axes = ()
    _check_axes(axes, "--reference-axes", text)
    return axes  # type: ignore[return-value]


def _check_axes(axes: tuple, field: str, got: str | None = None) -> None:
    if sorted(axes) != [0, 1, 2]:
        raise BodypadInputError("the .trc axes must name each column once", field=field,
                                expected="a permutation of 0,1,2 such as 2,0,1",
                                got=got if got is not None else ",".join(str(a) for a in axes))


def check_markers(markers: dict[str, np.ndarray], path: Path | None = None, *,
                  points: Sequence[str] = COMPARED) -> None:
    """Raise :class:`BodypadInputError` naming the markers ``points`` need (:data:`TRC_NAMES`) that ``markers``
    lacks (a reference of another marker set)."""
    missing = [TRC_NAMES[p] for p in points if TRC_NAMES[p] not in markers]
    if missing:
        raise BodypadInputError("the reference lacks markers the comparison needs", file=path,
                                expected=", ".join(TRC_NAMES[p] for p in points), got="missing " + ", ".join(missing))


def read_track(path: Path) -> list[dict[str, Any]]:
    """The records of a track JSON Lines file (CONVENTIONS §5)."""
    import json

    return [json.loads(ln) for ln in Path(path).read_text(encoding="utf-8").splitlines() if ln.strip()]


def compare_to_trc(records: Iterable[dict[str, Any]], trc_frames: np.ndarray, markers: dict[str, np.ndarray],
                   *, points: Sequence[str] = COMPARED) -> dict[str, Any]:
    """Per-point median distance (over tracked frames with a reference) and their mean, metres.

    :return: ``{"frames": n, "tracked": n, "tracked_fraction": f,
        "per_point_median_m": {name: m}, "mean_of_medians_m": m}``.
    """
    recs = list(records)
    row_of = {int(f): i for i, f in enumerate(trc_frames)}
    dists: dict[str, list[float]] = {p: [] for p in points}
    for r in recs:
        i = row_of.get(int(r["frame"]))
        if not r.get("tracked") or i is None:
            continue
        for p in points:
            ref = markers[TRC_NAMES[p]][i]
            if p in r["joints"] and np.all(np.isfinite(ref)):
                dists[p].append(float(np.linalg.norm(np.asarray(r["joints"][p]) - ref)))
    med = {p: float(np.median(d)) if d else float("nan") for p, d in dists.items()}
    tracked = sum(bool(r.get("tracked")) for r in recs)
    good = [v for v in med.values() if np.isfinite(v)]
    return {"frames": len(recs), "tracked": tracked, "tracked_fraction": tracked / max(len(recs), 1),
            "compared_frames": max((len(d) for d in dists.values()), default=0),
            "per_point_median_m": med, "mean_of_medians_m": float(np.mean(good)) if len(good) == len(med) else float("nan")}


def format_comparison(m: dict[str, Any]) -> str:
    """A readable table of :func:`compare_to_trc`'s result (millimetres)."""

    def mm(v: float) -> str:
        return f"{1000.0 * v:6.0f}" if np.isfinite(v) else "     –"

    lines = [f"against the reference: {m['tracked']} of {m['frames']} frames tracked "
             f"({100.0 * m['tracked_fraction']:.0f} %), {m.get('compared_frames', 0)} compared",
             "  point            marker     median distance, mm"]
    lines += [f"  {p:16s} {TRC_NAMES.get(p, ''):10s} {mm(v)}" for p, v in m["per_point_median_m"].items()]
    lines.append(f"  {'mean of medians':27s} {mm(m['mean_of_medians_m'])}")
    return "\n".join(lines)
