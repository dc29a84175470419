"""``bodypad track``: recorded multi-view videos + a calibration → track JSON Lines (CONVENTIONS §5–6).

Every frame is processed in order (lock-step). No clean background plate is
needed: silhouettes come from a background estimated from the clip itself
(``SegmentConfig.for_recording()``; a config file's own ``[segment]`` settings
replace those it names, the rest stay the recording's),
re-estimated once outside the player's hull; per frame only the player's
part of the hull is kept and the masks are made to agree with it
(:mod:`bodypad.pipeline.recording`); the fitter initialises from whatever
upright stance the player starts in. See docs/tracking-recordings.md.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any, Iterator, TextIO
from urllib.parse import urlencode

import numpy as np

__all__ = ["register", "run", "track", "resolve_segmenter", "recording_config", "overlay_set", "frame_record", "save_overlay"]

log = logging.getLogger(__name__)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("track", help="recorded videos + calibration → skeleton track (JSON Lines)",
                       description="Track the player in recorded multi-view videos. One --video per camera, "
                                   "in the calibration's camera order.")
    p.add_argument("--calibration", type=Path, required=True, metavar="FILE",
                   help="calibration: bodypad rig, Qualisys .qca.txt, Pose2Sim/anipose TOML, OpenCV YAML/XML")
    p.add_argument("--video", type=Path, action="append", required=True, metavar="FILE",
                   help="a video file or image folder, once per camera")
    p.add_argument("--out", type=Path, required=True, metavar="OUT.jsonl", help="where to write the track")
    p.add_argument("--config", type=Path, default=None, metavar="FILE", help="pad config (TOML/JSON)")
    p.add_argument("--segmenter", default="auto", metavar="NAME",
                   help="foreground extractor: 'personseg' (MediaPipe person segmentation with the clip background; "
                        "optional dependency), 'clip_mode' (background from the clip alone), any registered name, or "
                        "'auto' (default: personseg when MediaPipe is installed, else clip_mode; with --config, the "
                        "config's segment.method)")
    p.add_argument("--grammar", default=None, help="grammar name or file for command events (default: 'default')")
    p.add_argument("--offsets", default=None, help="per-camera frame offsets, comma-separated")
    p.add_argument("--overlay", type=Path, default=None, metavar="PNG",
                   help="also save the views of one frame with silhouettes and the tracked skeleton drawn on them")
    p.add_argument("--overlay-frame", type=int, default=None, metavar="N",
                   help="frame for --overlay (default: the middle of the recording)")
    p.add_argument("--reference", type=Path, default=None, metavar="REF.trc",
                   help="also compare the track with this reference (.trc: e.g. Pose2Sim's triangulation or motion "
                        "capture; row 'Frame# 1' is video frame 0, hand = wrist, foot = ankle) and print the per-point "
                        "median distances; read before tracking, so a bad file stops the run at once")
    p.add_argument("--reference-axes", default="2,0,1", metavar="I,J,K",
                   help="which .trc column becomes world x, y, z (default 2,0,1: an OpenSim Y-up .trc in a z-up "
                        "calibration's world, as Pose2Sim writes it)")
    p.add_argument("--reference-json", type=Path, default=None, metavar="OUT.json",
                   help="with --reference: also write the comparison as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def frame_record(index: int, t: float, fit: Any, pose: Any, events: list) -> dict[str, Any]:
    """One CONVENTIONS §5 line: frame, t, tracked, joints (metres, world; {} untracked), pose, events."""
    from bodypad.models.skeleton import JOINT_NAMES

    tracked = bool(fit is not None and fit.tracked and np.all(np.isfinite(fit.joints)))
    joints = {n: [round(float(v), 5) for v in fit.joints[i]] for i, n in enumerate(JOINT_NAMES)} if tracked else {}
    return {"frame": int(index), "t": round(float(t), 6), "tracked": tracked, "joints": joints,
            "pose": pose.as_dict() if (pose is not None and tracked) else None,
            "events": [ev.model_dump(mode="json") for ev in events]}


class _Bar:
    """A one-line progress bar on stderr (only when it is a terminal, or when forced)."""

    def __init__(self, total: int, enabled: bool, out: TextIO = sys.stderr) -> None:
        self.total, self.out, self.t0 = max(total, 1), out, time.perf_counter()
        self.enabled = enabled

    def update(self, done: int, tracked: int) -> None:
        if not self.enabled:
            return
        frac = min(done / self.total, 1.0)
        rate = done / max(time.perf_counter() - self.t0, 1e-9)
        self.out.write(f"\rtrack [{'#' * int(30 * frac):<30}] {done}/{self.total} frames, "
                       f"{tracked} tracked, {rate:4.1f} fps")
        self.out.flush()

    def done(self) -> None:
        if self.enabled:
            self.out.write("\n")
            self.out.flush()


def recording_config(config: Any = None) -> tuple[Any, str | None]:
    """The pad config ``bodypad track`` runs with, and the extractor the config names itself (or None).

    No clean plate: the recording's segmentation settings (background from the clip, no rim erosion:
    ``SegmentConfig.for_recording()``) and fit (the phantom cover and the flank retry:
    ``FitConfig.for_recording()``) under whatever ``config`` (a file, a dict, a PadConfig or None) sets
    itself; a config that only changes a fit option keeps them (before 23 Dec it brought the live camera's
    segmentation back: 13 of 100 Pose2Sim frames tracked instead of 99-100).
    """
    from bodypad.models.config import load_config
    from bodypad.models.config.fit import FitConfig
    from bodypad.models.config.segment import SegmentConfig

    user = load_config(config)
    cfg = user.model_copy(update={"segment": overlay_set(SegmentConfig.for_recording(), user.segment),
                                  "fit": overlay_set(FitConfig.for_recording(), user.fit)})
    named = "segment" in user.model_fields_set and "method" in user.segment.model_fields_set
    return cfg, (user.segment.method if named else None)


def overlay_set(base: Any, given: Any) -> Any:
    """``base`` (a pydantic model) with the fields ``given`` (the same model type) explicitly sets — read from a
    file, passed to the constructor or assigned — replacing base's, nested models field by field."""
    from pydantic import BaseModel

    update = {}
    for name in given.model_fields_set:
        mine, theirs = getattr(base, name), getattr(given, name)
        both = isinstance(mine, BaseModel) and type(mine) is type(theirs)
        update[name] = overlay_set(mine, theirs) if both else theirs
    return base.model_copy(update=update)


def resolve_segmenter(name: str | None, registry: Any, *, configured: str | None = None) -> str:
    """The foreground extractor ``bodypad track`` uses: ``name``, or for ``'auto'`` / None the best one installed.

    ``'auto'``: ``configured`` (a config file's ``segment.method``) if given,
    else ``personseg`` when it is registered and MediaPipe is installed, else
    ``clip_mode``. Asking for ``personseg`` without MediaPipe raises
    :class:`bodypad.errors.ConfigError` naming what to install; an unknown name
    raises :class:`bodypad.errors.BodypadInputError` listing the registered ones.
    """
    from bodypad.errors import ConfigError

    if name in (None, "auto"):
        if configured is not None:
            return configured
        if "personseg" in registry.foreground and _personseg_available():
            return "personseg"
        return "clip_mode"
    registry.foreground_factory(name)  # unknown names fail here, listing the known ones
    if name == "personseg" and not _personseg_available():
        from bodypad_personseg.extractor import INSTALL

        raise ConfigError("--segmenter personseg needs MediaPipe (an optional dependency, not installed with bodypad)",
                          field="--segmenter", expected=INSTALL, got="mediapipe not installed")
    return name


def _personseg_available() -> bool:
    try:
        from bodypad_personseg import available
    except ImportError:
        return False
    return available()


def track(calibration: Path, videos: list[Path], *, config: Any = None, grammar: Any = None,
          offsets: list[int] | None = None, registry: Any = None, overlay: Path | None = None,
          overlay_frame: int | None = None, segmenter: str | None = "auto") -> Iterator[dict[str, Any]]:
    """Yield CONVENTIONS §5 records, one per frame set of the recording, in order.

    ``segmenter``: the foreground extractor (:func:`resolve_segmenter`).

    With ``overlay``, frame ``overlay_frame`` (default: the middle one) is
    also saved as a PNG mosaic of the views with silhouettes and the tracked
    skeleton drawn on them.

    Raises :class:`bodypad.SourceError` / :class:`bodypad.RigError` for bad inputs.
    """
    from bodypad.pipeline.interpret import make_interpreter
    from bodypad.pipeline.recording import RecordingSegmenter, RecordingStages, prime_from_clip
    from bodypad.pipeline.run import Pipeline
    from bodypad.pipeline.types import FrameResult
    from bodypad.plugins import make_plugin_manager

    cfg, configured = recording_config(config)
    reg = registry if registry is not None else make_plugin_manager()
    method = resolve_segmenter(segmenter, reg, configured=configured)
    if method != cfg.segment.method:
        cfg = cfg.model_copy(update={"segment": cfg.segment.model_copy(update={"method": method})})
    log.info("bodypad track: foreground extractor %r", method)
    query = [("calibration", str(calibration))] + [("video", str(v)) for v in videos]
    if offsets:
        query.append(("offsets", ",".join(str(o) for o in offsets)))
    uri = "recorded://?" + urlencode(query)
    open_backend = reg.backend("recorded")
    with open_backend(uri, rig=None, config=cfg) as backend:
        interp = make_interpreter(config=cfg, registry=reg, grammar=grammar)
        pipe = Pipeline(backend.rig, cfg, reg, interpreter=interp)
        pipe.segmenter = RecordingSegmenter(backend.rig, cfg.segment, reg)
        if hasattr(reg.foreground_factory(method), "prime"):  # background from frames spread over the whole clip
            with open_backend(uri, rig=None, config=cfg) as sampler:
                n = int(getattr(sampler, "n_frames", 0) or cfg.segment.clip.frames)
                step = max(1, n // cfg.segment.clip.frames)
                sample = [list(fs.images) for fs in sampler if fs.index % step == 0]
            info = prime_from_clip(pipe.segmenter, pipe.carver, pipe.cameras, sample, passes=1)
            del sample
            log.info("clip background from %d frame sets (every %d), %d pass(es) outside the player's hull",
                     info["frames"], step, info["passes"])
        stages = RecordingStages(pipe.carver, pipe.cameras, shadow=cfg.segment.shadow)
        n_frames = int(getattr(backend, "n_frames", 0) or 0)
        at = overlay_frame if overlay_frame is not None else n_frames // 2
        for fs in backend:
            masks = pipe.segmenter.apply(list(fs.images))
            masks, body = stages(masks, [pipe.segmenter.last_shadow(c) for c in range(len(masks))])
            fit = pipe.tracker.update(body, fs.t)
            pose, events = interp.update(fit, fs.t, fs.index)
            if overlay is not None and fs.index == at:
                res = FrameResult(index=fs.index, t=fs.t, arrival=fs.arrival, masks=masks, hull=body, fit=fit)
                save_overlay(overlay, fs.images, res, pipe.cameras)
            yield frame_record(fs.index, fs.t, fit, pose, events)


def save_overlay(path: Path, images: Any, result: Any, cameras: Any, *, width: int = 1600) -> Path:
    """Save the views (silhouettes tinted, tracked skeleton projected) as one PNG mosaic."""
    import cv2

    from bodypad.view.mosaic import mosaic

    h, w = next(im.shape[:2] for im in images if im is not None)
    cols = int(np.ceil(np.sqrt(len(images))))
    rows = int(np.ceil(len(images) / cols))
    size = (width, int(round(width * rows * h / (cols * w))))
    fit = result.fit
    joints = np.asarray(fit.joints, dtype=float) if fit is not None and fit.tracked else None
    img = mosaic(list(images), list(result.masks), joints, cameras, size=size)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), img):
        from bodypad.errors import SourceError

        raise SourceError("cannot write the overlay image", file=path)
    log.info("overlay of frame %d written to %s", result.index, path)
    return path


def run(args: argparse.Namespace) -> int:
    from bodypad.errors import SourceError

    offsets = None
    if args.offsets:
        try:
            offsets = [int(x) for x in args.offsets.split(",")]
        except ValueError:
            raise SourceError("offsets must be whole frame numbers", field="--offsets",
                              expected="comma-separated integers", got=args.offsets) from None
    reference = _read_reference(args)  # before the videos: a bad reference must not cost a whole run
    for v in args.video:
        if not v.exists():
            raise SourceError("video not found", file=v)
    total = _count_frames(args.video)
    bar = _Bar(total, enabled=not args.quiet and sys.stderr.isatty())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    done = tracked = 0
    tmp = args.out.with_name(args.out.name + ".part")
    try:
        with tmp.open("w", encoding="utf-8") as fh:
            for rec in track(args.calibration, list(args.video), config=args.config, grammar=args.grammar,
                             offsets=offsets, overlay=args.overlay, overlay_frame=args.overlay_frame,
                             segmenter=args.segmenter):
                fh.write(json.dumps(rec, separators=(",", ":")) + "\n")
                done += 1
                tracked += rec["tracked"]
                bar.update(done, tracked)
        tmp.replace(args.out)
    finally:
        bar.done()
        if tmp.exists():
            tmp.unlink()
    print(f"bodypad track: {done} frames, {tracked} tracked ({100.0 * tracked / max(done, 1):.0f} %) → {args.out}",
          file=sys.stderr)
    if reference is not None:
        _report_reference(args, reference)
    return 0


def _read_reference(args: argparse.Namespace) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
    """``--reference``'s frames and markers, checked (markers present), or None without it."""
    from bodypad.errors import BodypadInputError
    from bodypad.harness.track_metrics import check_markers, parse_axes, read_trc

    if args.reference is None:
        if args.reference_json is not None:
            raise BodypadInputError("--reference-json needs --reference", field="--reference-json",
                                    expected="--reference REF.trc as well", got=str(args.reference_json))
        return None
    frames, markers = read_trc(args.reference, axes=parse_axes(args.reference_axes))
    check_markers(markers, args.reference)
    return frames, markers


def _report_reference(args: argparse.Namespace, reference: tuple[np.ndarray, dict[str, np.ndarray]]) -> None:
    """Compare the written track with the reference: a table on stdout, and ``--reference-json``."""
    from bodypad.harness.track_metrics import compare_to_trc, format_comparison, read_track

    m = compare_to_trc(read_track(args.out), *reference)
    print(format_comparison(m))
    if args.reference_json is not None:
        def finite(v: Any) -> Any:  # JSON has no NaN: a point never compared is null
            if isinstance(v, dict):
                return {k: finite(x) for k, x in v.items()}
            return None if isinstance(v, float) and not np.isfinite(v) else v

        out = {"reference": str(args.reference), "track": str(args.out), **finite(m)}
        args.reference_json.parent.mkdir(parents=True, exist_ok=True)
        args.reference_json.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")


def _count_frames(videos: list[Path]) -> int:
    """Frames in the shortest video (for the progress bar; 0 if unknown)."""
    import cv2

    counts = []
    for v in videos:
        if v.is_dir():
            counts.append(sum(1 for p in v.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp")))
            continue
        cap = cv2.VideoCapture(str(v))
        counts.append(int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) if cap.isOpened() else 0)
        cap.release()
    return min(counts) if counts else 0
