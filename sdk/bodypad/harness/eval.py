"""``bodypad eval``: the pipeline on the synthetic world, compared with its truth afterwards.

Lock-step, simulated time (CONVENTIONS §6): every frame is processed, so the
results do not depend on the machine's speed. The pipeline sees only the
rendered images; the truth is read beside them and compared afterwards.

Each stage's metrics are pure functions in ``harness/*_metrics.py``; this
module runs the worlds, collects per-frame records, and composes the JSON.
Stages that do not exist yet are reported as absent (``"stages"`` lists what ran).
"""

from __future__ import annotations

import importlib
import logging
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["run_eval", "format_table", "SequenceRecord", "run_sequence", "SUBJECTS", "SEQUENCES"]

log = logging.getLogger(__name__)

SUBJECTS = ("woman", "man", "broad_man")
SEQUENCES = ("session",)


def _maybe(module: str) -> Any | None:
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        log.info("eval: %s not available (%s)", module, exc)
        return None


@dataclass
class SequenceRecord:
    """Per-frame outputs and truth of one (subject, sequence) run."""

    subject: str
    sequence: str
    fps: float
    truths: list = field(default_factory=list)          # Truth per frame (masks dropped after scoring)
    joints: list = field(default_factory=list)          # (15, 3) or None per frame
    tracked: list = field(default_factory=list)         # bool per frame
    poses: list = field(default_factory=list)           # Pose | None per frame
    events: list = field(default_factory=list)          # list of events per frame
    seg: list = field(default_factory=list)             # per-frame segmentation scores (dict) or None
    timings: list = field(default_factory=list)


class _Progress:
    def __init__(self, total: int, label: str, enabled: bool) -> None:
        self.total, self.label, self.enabled = total, label, enabled and sys.stderr.isatty()
        self.t0 = time.perf_counter()

    def update(self, i: int) -> None:
        if not self.enabled or (i % 10 and i != self.total):
            return
        frac = i / max(self.total, 1)
        bar = "#" * int(30 * frac)
        rate = i / max(time.perf_counter() - self.t0, 1e-9)
        print(f"\r{self.label:<22} [{bar:<30}] {i}/{self.total} {rate:5.1f} fps", end="", file=sys.stderr)
        if i == self.total:
            print(file=sys.stderr)


def run_sequence(*, subject: str, motion: Any, seconds: float | None, voxel_m: float, cameras: int,
                 progress: bool = True, scenario: tuple[str, ...] | None = None) -> SequenceRecord:
    """Run the whole pipeline over one synthetic world and keep what the metrics need."""
    from bodypad.capture.backend import FrameSet
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager
    from bodypad.synthetic import World

    kwargs: dict[str, Any] = dict(subject=subject, motion=motion, cameras=cameras, seconds=seconds)
    if scenario is not None:
        kwargs["scenario"] = scenario
    world = World(**kwargs)
    lo, hi = world.play_volume
    config = PadConfig.model_validate({"carve": {"voxel_m": voxel_m}})
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=voxel_m)
    registry = make_plugin_manager()
    interpreter = None
    interp_mod = _maybe("bodypad.pipeline.interpret")
    if interp_mod is not None and hasattr(interp_mod, "make_interpreter"):
        interpreter = interp_mod.make_interpreter(config=config, registry=registry)
    pipe = Pipeline(world.rig, config, registry, grid=grid, interpreter=interpreter)
    seg_metrics = _maybe("bodypad.harness.seg_metrics")
    name = motion if isinstance(motion, str) else Path(str(motion)).stem
    rec = SequenceRecord(subject=subject, sequence=str(name), fps=world.fps)
    bar = _Progress(world.n_frames, f"{subject}/{name}", progress)
    for i in range(world.n_frames):
        images, truth = world.render(i)
        res = pipe.process(FrameSet(index=i, t=truth.t, images=tuple(images)))
        if seg_metrics is not None and truth.player_present:
            rec.seg.append(seg_metrics.frame_scores(res.masks, truth))
        else:
            rec.seg.append(None)
        rec.truths.append(_light_truth(truth))
        fit = res.fit
        rec.tracked.append(bool(fit is not None and fit.tracked))
        rec.joints.append(None if fit is None or not fit.tracked else np.array(fit.joints, dtype=float))
        rec.poses.append(res.pose)
        rec.events.append(list(res.events))
        rec.timings.append(res.timings_ms)
        bar.update(i + 1)
    return rec


def _light_truth(truth: Any) -> Any:
    """The truth without its images (masks), to keep memory flat over long runs."""
    import dataclasses

    try:
        return dataclasses.replace(truth, player_masks=[], shadow_masks=[], part_labels=[])
    except (TypeError, ValueError):
        return truth


def run_eval(*, subject: str | None = None, motion: Path | None = None, seconds: float | None = None,
             voxel_m: float = 0.02, cameras: int = 4, progress: bool = True) -> dict[str, Any]:
    """Run every requested (subject, sequence) and compose the CONVENTIONS §6 keys.

    Returns a dict with the overall keys plus ``"sequences"``: the same keys
    per (subject, sequence).
    """
    from bodypad.errors import BodypadInputError

    subjects = (subject,) if subject else SUBJECTS
    for s in subjects:
        if s not in SUBJECTS:
            raise BodypadInputError("unknown subject", field="--subject", expected=", ".join(SUBJECTS), got=s)
    motions: tuple[Any, ...] = (motion,) if motion is not None else SEQUENCES
    if motion is not None and not Path(motion).is_file():
        raise BodypadInputError("motion file not found", file=motion)
    records = []
    for s in subjects:
        for m in motions:
            records.append(run_sequence(subject=s, motion=m, seconds=seconds, voxel_m=voxel_m,
                                        cameras=cameras, progress=progress))
    result = summarise(records)
    result["sequences"] = {f"{r.subject}/{r.sequence}": summarise([r]) for r in records}
    result["config"] = {"voxel_m": voxel_m, "cameras": cameras, "seconds": seconds,
                        "subjects": list(subjects), "motions": [str(m) for m in motions]}
    return result


def summarise(records: list[SequenceRecord]) -> dict[str, Any]:
    """The CONVENTIONS §6 keys over several sequence records (whatever the stages can say)."""
    out: dict[str, Any] = {"stages": []}
    counted = [[bool(t.in_volume and t.player_present) for t in r.truths] for r in records]
    out["frames"] = int(sum(sum(c) for c in counted))

    seg = [s for r in records for s in r.seg if s is not None]
    seg_metrics = _maybe("bodypad.harness.seg_metrics")
    if seg and seg_metrics is not None:
        out["stages"].append("segment")
        out.update(seg_metrics.summarise(seg))

    fit_metrics = _maybe("bodypad.harness.fit_metrics")
    if fit_metrics is not None:
        out["stages"].append("fit")
        out.update(fit_metrics.summarise(records, counted))

    cmd_metrics = _maybe("bodypad.harness.command_metrics")
    if cmd_metrics is not None:
        out["stages"].append("interpret")
        out.update(cmd_metrics.summarise(records, counted))

    times = [t for r in records for t in r.timings]
    if times:
        out["stage_ms_median"] = {k: float(np.median([t[k] for t in times if k in t])) for k in times[0]}
    return out


def format_table(result: dict[str, Any]) -> str:
    """A readable table of the main keys, overall and per sequence."""
    keys = ("frames", "mpjpe_m", "tracked_fraction", "segmentation_iou", "pose_agreement")
    rows = [("overall", result)] + list(result.get("sequences", {}).items())
    lines = ["bodypad eval", f"  {'sequence':<24}" + "".join(f"{k:>18}" for k in keys)]
    for name, r in rows:
        cells = []
        for k in keys:
            v = r.get(k)
            cells.append(f"{v:>18.4f}" if isinstance(v, float) else f"{str(v if v is not None else '-'):>18}")
        lines.append(f"  {name:<24}" + "".join(cells))
    ft = result.get("fit_table")
    if ft:
        lines.append("  fit table (overall)        good    fair    poor")
        for g, v in ft.items():
            lines.append(f"    {g:<24}{v['good']:8.3f}{v['fair']:8.3f}{v['poor']:8.3f}")
    cm = result.get("commands")
    if cm:
        lines.append("  commands: " + ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in cm.items()))
    return "\n".join(lines)
