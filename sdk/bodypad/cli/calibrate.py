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

import cv2

from bodypad.errors import BodypadInputError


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
    pi.add_argument("--fix-k3", action="store_true", help="fit k1, k2, p1, p2 only (steadier with few views)")
    _out_args(pi)
    pi.set_defaults(func=run_intrinsics)

    pe = verbs.add_parser("extrinsics", help="camera poses from a board on the floor (world: z up, metres)")
    pe.add_argument("--intrinsics", required=True, nargs="+", type=Path,
                    help="calibration file(s) holding every camera's intrinsics (any supported format)")
    pe.add_argument("--images", required=True, action="append", metavar="NAME=GLOB",
                    help="one per camera: its board views; views are matched across cameras by sorted file order")
    _board_args(pe)
    pe.add_argument("--floor-view", type=int, default=0,
                    help="index (in sorted order) of the view with the board on the floor (default 0)")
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


def _report_dir(args: argparse.Namespace) -> Path:
    return args.report if args.report is not None else args.out.with_name(args.out.stem + "-report")


def run_intrinsics(args: argparse.Namespace) -> int:
    from bodypad.calibration import calibrate_intrinsics, parse_board
    from bodypad.calibration.frames import load_views
    from bodypad.calibration.report import intrinsics_text, write_intrinsics_report
    from bodypad.io.rigfile import save_rig
    from bodypad.models.camera import Rig

    board = parse_board(args.board, args.square)
    if not (args.every > 0):
        raise BodypadInputError("must be positive", field="--every", expected="> 0 seconds", got=str(args.every))
    images, labels = load_views(_glob(args.images, "--images"), every_s=args.every)
    result = calibrate_intrinsics(images, board, name=args.camera, fix_k3=args.fix_k3, sources=labels)
    save_rig(Rig(cameras=[result.camera], metadata={"calibration": "intrinsics", "board": args.board,
                                                      "square_m": args.square}), args.out)
    written = write_intrinsics_report(result, images, _report_dir(args))
    print(intrinsics_text(result), end="")
    print(f"wrote {args.out} and {', '.join(str(p) for p in written)}")
    return 0


def run_extrinsics(args: argparse.Namespace) -> int:
    from bodypad.calibration import calibrate_extrinsics, detect_corners, parse_board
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
    counts = {n: len(per_cam[n]) for n in names}
    if len(set(counts.values())) != 1:
        raise BodypadInputError("views are matched by sorted file order, so every camera needs as many images",
                                field="--images", expected="the same number of images per camera",
                                got=", ".join(f"{n}: {k}" for n, k in counts.items()))
    V = next(iter(counts.values()))
    views: list[dict[int, object]] = [{} for _ in range(V)]
    images: list[list[object]] = [[] for _ in names]
    for c, name in enumerate(names):
        for v, f in enumerate(per_cam[name]):
            im = cv2.imread(f)
            if im is None:
                raise BodypadInputError("cannot read the image", file=f, expected="an image file", got="unreadable")
            views[v][c] = detect_corners(im, board)
            images[c].append(im if views[v][c] is not None else None)
            if views[v][c] is None:
                print(f"{f}: board not found; view skipped for {name}")
    result = calibrate_extrinsics(cams, views, board, floor_view=args.floor_view,
                                  metadata={"board": args.board, "square_m": args.square})
    save_rig(result.rig, args.out)
    sources = [per_cam[n] for n in names]
    written = write_extrinsics_report(result, images, _report_dir(args), sources=sources)
    print(extrinsics_text(result, sources=sources), end="")
    print(f"wrote {args.out} and {', '.join(str(p) for p in written)}")
    return 0


def run_convert(args: argparse.Namespace) -> int:
    from bodypad.io.rigfile import detect_format, load_rig, save_rig

    rig = load_rig(args.input)
    save_rig(rig, args.out)
    print(f"{args.input} ({detect_format(args.input)}, {len(rig)} cameras: {', '.join(rig.names)}) → {args.out}")
    return 0
