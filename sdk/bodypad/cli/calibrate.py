"""``bodypad calibrate``: checkerboard calibration and calibration-file conversion.

    bodypad calibrate intrinsics --images 'int_cam01/*.jpg' --board 4x7 --square 0.06 --camera cam_01 --out cam_01.toml
    bodypad calibrate extrinsics --intrinsics cam_01.toml cam_02.toml --images cam_01='floor/cam01_*.png' \\
        --images cam_02='floor/cam02_*.png' --board 4x7 --square 0.06 --out rig.toml
    bodypad calibrate convert Calib.qca.txt --out rig.toml

Each writes a rig file (CONVENTIONS §7) and, for the calibrations, a
reprojection report (text + one picture per camera) into ``--report``
(default: ``<out stem>-report/`` beside the output).
"""

from __future__ import annotations

import argparse
import glob
from pathlib import Path

from typing import TYPE_CHECKING

import cv2
import numpy as np

from bodypad.errors import BodypadInputError

if TYPE_CHECKING:
    from bodypad.calibration.board import Board


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="calibrate cameras from checkerboard images, or convert a calibration")
    verbs = p.add_subparsers(dest="verb", metavar="VERB", parser_class=type(p))
    verbs.required = True

    pi = verbs.add_parser("intrinsics", help="one camera's matrix and distortion from checkerboard images")
    pi.add_argument("--images", required=True, help="glob of the camera's board images or videos (quote it)")
    pi.add_argument("--every", type=float, default=0.5, metavar="SECONDS",
                    help="for videos: use one frame every SECONDS (default 0.5)")
    _board_args(pi)
    pi.add_argument("--camera", default="cam_01", help="the camera's name in the rig file (default cam_01)")
    pi.add_argument("--device-id", default=None, help="the camera's stable identity (see `bodypad cameras`), stored in the rig")
    pi.add_argument("--k3", choices=("auto", "fit", "fix"), default="auto",
                    help="fit the k3 distortion term: auto = only with ≥ 12 views covering ¾ of the image (default)")
    _out_args(pi)
    pi.set_defaults(func=run_intrinsics)

    pe = verbs.add_parser("extrinsics", help="camera poses from a board on the floor (world: z up, metres)")
    pe.add_argument("--intrinsics", required=True, nargs="+", type=Path,
                    help="calibration file(s) holding every camera's intrinsics (any supported format)")
    pe.add_argument("--images", required=True, action="append", metavar="NAME=GLOB",
                    help="one per camera: its board images (matched across cameras by sorted file order), "
                         "or one video per camera, all recorded together (frames matched by index)")
    _board_args(pe)
    pe.add_argument("--floor-view", type=int, default=0,
                    help="index (in sorted order, or of the sampled frame sets) of the view with the board on the floor (default 0)")
    pe.add_argument("--every", type=float, default=0.5, metavar="SECONDS",
                    help="with one video per camera (recorded together): use a frame set every SECONDS (default 0.5)")
    _out_args(pe)
    pe.set_defaults(func=run_extrinsics)

    pc = verbs.add_parser("convert", help="any supported calibration → bodypad rig file")
    pc.add_argument("input", type=Path, help="bodypad/Pose2Sim/anipose TOML, Qualisys .qca.txt, OpenCV YAML/XML")
    pc.add_argument("--out", required=True, type=Path, help="rig file to write (.toml)")
    pc.set_defaults(func=run_convert)


def _board_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--board", required=True, help="inner corners COLSxROWS, e.g. 4x7 (for a floor board the first runs along world x)")
    p.add_argument("--square", required=True, type=float, help="square size, metres (e.g. 0.06)")


def _out_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, type=Path, help="rig file to write (.toml)")
    p.add_argument("--report", type=Path, default=None, help="report folder (default: <out stem>-report/)")


def _glob(pattern: str, what: str) -> list[str]:
    files = sorted(glob.glob(pattern, recursive=True))
    if not files:
        raise BodypadInputError("no files match", field=what, expected="image files matching the glob", got=pattern)
    return files


def _check_every(every: float) -> None:
    if not (every > 0):
        raise BodypadInputError("must be positive", field="--every", expected="> 0 seconds", got=str(every))


def _report_dir(args: argparse.Namespace) -> Path:
    return args.report if args.report is not None else args.out.with_name(args.out.stem + "-report")


def run_intrinsics(args: argparse.Namespace) -> int:
    from bodypad.calibration import calibrate_from_corners, detect_corners, parse_board
    from bodypad.calibration.frames import iter_views
    from bodypad.calibration.report import intrinsics_text, thumbnail, write_intrinsics_report
    from bodypad.io.rigfile import save_rig
    from bodypad.models.camera import Rig

    board = parse_board(args.board, args.square)
    _check_every(args.every)
    labels, corners, thumbs = [], [], []
    size = None
    for label, im in iter_views(_glob(args.images, "--images"), every_s=args.every):
        if size is None:
            size = (im.shape[1], im.shape[0])
        elif size != (im.shape[1], im.shape[0]):
            raise BodypadInputError("all images of one camera must have the same size", file=label,
                                    expected=f"{size[0]}x{size[1]}", got=f"{im.shape[1]}x{im.shape[0]}")
        pts = detect_corners(im, board)
        if pts is None:
            print(f"{label}: board not found; view skipped")
        labels.append(label)
        corners.append(pts)
        thumbs.append(thumbnail(im) if pts is not None else None)
    if size is None:
        raise BodypadInputError("no frames in the given files", field="--images", expected="images or video frames",
                                got="none")
    result = calibrate_from_corners(corners, size, board, name=args.camera, fix_k3={"auto": None, "fit": False, "fix": True}[args.k3], sources=labels)
    camera = result.camera.model_copy(update={"device_id": args.device_id}) if args.device_id else result.camera
    save_rig(Rig(cameras=[camera], metadata={"calibration": "intrinsics", "board": args.board,
                                               "square_m": args.square, "error": result.rms_px}), args.out)
    written = write_intrinsics_report(result, thumbs, _report_dir(args))
    print(intrinsics_text(result), end="")
    print(f"wrote {args.out} and {', '.join(str(p) for p in written)}")
    return 0


def run_extrinsics(args: argparse.Namespace) -> int:
    from bodypad.calibration import calibrate_extrinsics, parse_board
    from bodypad.calibration.frames import is_video, iter_synced_views
    from bodypad.calibration.report import extrinsics_text, write_extrinsics_report
    from bodypad.io.rigfile import load_rig, save_rig

    board = parse_board(args.board, args.square)
    cams = []
    for f in args.intrinsics:
        cams += load_rig(f).cameras
    names = [c.name for c in cams]
    if len(set(names)) != len(names):
        raise BodypadInputError("camera names repeat across the intrinsics files", field="--intrinsics",
                                expected="each camera once", got=", ".join(names))
    per_cam: dict[str, list[str]] = {}
    for item in args.images:
        name, sep, pattern = item.partition("=")
        if not sep:
            raise BodypadInputError("each --images needs a camera name", field="--images", expected="NAME=GLOB",
                                    got=item)
        if name not in names:
            raise BodypadInputError("unknown camera", field="--images", expected=f"one of {', '.join(names)}", got=name)
        per_cam[name] = _glob(pattern, f"--images {name}")
    missing = [n for n in names if n not in per_cam]
    if missing:
        raise BodypadInputError("every camera needs its board images", field="--images",
                                expected="NAME=GLOB for each camera", got=f"none for {', '.join(missing)}")
    _check_every(args.every)
    videos = [len(per_cam[n]) == 1 and is_video(per_cam[n][0]) for n in names]
    views: list[dict[int, np.ndarray | None]] = []
    thumbs: list[list[np.ndarray | None]] = [[] for _ in names]
    sources: list[list[str]] = [[] for _ in names]
    if all(videos):  # videos recorded together: frame sets sampled every --every seconds
        for t, frames in iter_synced_views([per_cam[n][0] for n in names], every_s=args.every):
            views.append(_detect_set(frames, board, names, [f"{per_cam[n][0]}@{t:.2f}s" for n in names],
                                     thumbs, sources, thorough=False))
    else:
        if any(videos) or any(is_video(f) for n in names for f in per_cam[n]):
            raise BodypadInputError("give either one video per camera or images for every camera",
                                    field="--images", expected="NAME=VIDEO for all, or NAME=GLOB of images for all",
                                    got="a mix")
        counts = {n: len(per_cam[n]) for n in names}
        if len(set(counts.values())) != 1:
            raise BodypadInputError("views are matched by sorted file order, so every camera needs as many images",
                                    field="--images", expected="the same number of images per camera",
                                    got=", ".join(f"{n}: {k}" for n, k in counts.items()))
        for v in range(next(iter(counts.values()))):
            frames = [_read_image(per_cam[n][v]) for n in names]
            views.append(_detect_set(frames, board, names, [per_cam[n][v] for n in names], thumbs, sources))
    result = calibrate_extrinsics(cams, views, board, floor_view=args.floor_view,
                                  metadata={"board": args.board, "square_m": args.square})
    save_rig(result.rig, args.out)
    written = write_extrinsics_report(result, thumbs, _report_dir(args), sources=sources)
    print(extrinsics_text(result, sources=sources), end="")
    print(f"wrote {args.out} and {', '.join(str(p) for p in written)}")
    return 0


def _read_image(path: str) -> np.ndarray:
    im = cv2.imread(path)
    if im is None:
        raise BodypadInputError("cannot read the image", file=path, expected="an image file", got="unreadable")
    return im


def _detect_set(frames: list[np.ndarray], board: "Board", names: list[str], labels: list[str],
                thumbs: list[list[np.ndarray | None]], sources: list[list[str]], *,
                thorough: bool = True) -> dict[int, np.ndarray | None]:
    """One view: detect the board in each camera's frame; keep thumbnails and labels for the report.

    Video frame sets use the fast detector only (``thorough=False``): there are many of them.
    """
    from bodypad.calibration import detect_corners
    from bodypad.calibration.report import thumbnail

    view: dict[int, np.ndarray | None] = {}
    for c, (im, label) in enumerate(zip(frames, labels)):
        pts = detect_corners(im, board, thorough=thorough)
        view[c] = pts
        thumbs[c].append(thumbnail(im) if pts is not None else None)
        sources[c].append(label)
        if pts is None:
            print(f"{label}: board not found; view skipped for {names[c]}")
    return view


def run_convert(args: argparse.Namespace) -> int:
    from bodypad.io.rigfile import detect_format, load_rig, save_rig

    rig = load_rig(args.input)
    save_rig(rig, args.out)
    print(f"{args.input} ({detect_format(args.input)}, {len(rig)} cameras: {', '.join(rig.names)}) → {args.out}")
    return 0
