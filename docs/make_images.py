"""Make the pictures of docs/: the demo's view (README, index) and one frame through the pipeline (concepts).

    python docs/make_images.py [--demo-frame N] [--pipeline-frame N]

Both come from the real pipeline on the synthetic world (no truth is drawn),
so they show what bodypad does today. Look at them after running.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
IMAGES = HERE / "images"


def demo_view(frame: int, out: Path) -> None:
    """The rendered view of ``bodypad demo`` at ``frame``."""
    from bodypad_demo.app import DemoOptions, run_demo

    run_demo(DemoOptions(stills={frame: out}, max_seconds=frame / 25.0 + 0.2))
    print(f"wrote {out}")


def _arrow(img: np.ndarray, x0: int, x1: int, y: int) -> None:
    cv2.arrowedLine(img, (x0, y), (x1, y), (200, 200, 200), 2, cv2.LINE_AA, tipLength=0.35)


def pipeline_picture(frame: int, out: Path, *, subject: str = "man", motion: str = "commands") -> None:
    """One frame through the stages: image → silhouette → voxels → skeleton → pose → command."""
    import bodypad
    from bodypad.capture import FrameSet
    from bodypad.pipeline.grammars import resolve_grammars
    from bodypad.pipeline.interpret import Interpreter
    from bodypad.pipeline.run import Pipeline
    from bodypad.synthetic import World
    from bodypad.view.mosaic import camera_panel
    from bodypad.view.scene import scene_panel

    world = World(subject, motion=motion, seed=0)
    cfg = bodypad.PadConfig()
    reg = bodypad.make_plugin_manager()
    interp = Interpreter(cfg.interpret, resolve_grammars(None, registry=reg, config=cfg.interpret))
    pipe = Pipeline(world.rig, cfg, reg, interpreter=interp)
    fired: list[str] = []
    res = images = None
    for i in range(frame + 1):  # lock-step from the start: the background model learns the empty scene
        images = world.frame(i)
        res = pipe.process(FrameSet(index=i, t=i / world.fps, images=tuple(images)))
        fired += [f"{e.name} ({e.t:.2f} s)" for e in res.events if getattr(e, "type", "") == "command"]
    assert res is not None and images is not None
    cam = 0
    tile = (300, 225)
    W, H = 5 * 300 + 4 * 40 + 40, 225 + 90
    img = np.full((H, W, 3), 24, np.uint8)
    lo, hi = world.play_volume
    if res.hull is not None and len(res.hull):  # frame the player, not the whole volume
        c = np.median(res.hull.centres, axis=0)
        lo, hi = np.array([c[0] - 0.7, c[1] - 0.7, 0.0]), np.array([c[0] + 0.7, c[1] + 0.7, 2.0])
    joints = np.asarray(res.fit.joints) if res.fit is not None and res.fit.tracked else None
    hull = res.hull
    panels = [
        ("1 camera images", camera_panel(images[cam], None, None, size=tile, name=world.rig.cameras[cam].name)),
        ("2 silhouettes", camera_panel(np.dstack([res.masks[cam].astype(np.uint8) * 255] * 3)
                                       if res.masks[cam] is not None else None, None, None, size=tile)),
        ("3 voxel hull", scene_panel(hull.centres if hull is not None else None, None, size=tile, lo=lo, hi=hi,
                                     voxel_m=hull.voxel_m if hull is not None else 0.02, label="")),
        ("4 fitted skeleton", scene_panel(None, joints, size=tile, lo=lo, hi=hi, label="")),
    ]
    x = 20
    for k, (title, p) in enumerate(panels):
        img[50:50 + tile[1], x:x + tile[0]] = p
        cv2.putText(img, title, (x, 36), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (240, 240, 240), 1, cv2.LINE_AA)
        _arrow(img, x + tile[0] + 6, x + tile[0] + 34, 50 + tile[1] // 2)
        x += tile[0] + 40
    cv2.putText(img, "5 pose -> command", (x, 36), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (240, 240, 240), 1, cv2.LINE_AA)
    pose = res.pose.as_dict() if res.pose is not None else {}
    y = 80
    for key in ("left_arm", "right_arm", "left_leg", "right_leg", "torso"):
        cv2.putText(img, f"{key:<10} {pose.get(key, '-')}", (x, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55,
                    (60, 230, 255), 1, cv2.LINE_AA)
        y += 26
    last = fired[-1] if fired else "none yet"
    cv2.putText(img, f"command: {last}", (x, y + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (120, 255, 120), 2,
                cv2.LINE_AA)
    cv2.putText(img, f"synthetic world, frame {frame}: the pipeline's own output at each stage (no ground truth)",
                (20, H - 14), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (150, 150, 150), 1, cv2.LINE_AA)
    cv2.imwrite(str(out), img)
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--demo-frame", type=int, default=255)
    p.add_argument("--pipeline-frame", type=int, default=180)
    p.add_argument("--only", choices=("demo", "pipeline"), default=None)
    args = p.parse_args(argv)
    IMAGES.mkdir(exist_ok=True)
    if args.only in (None, "pipeline"):
        pipeline_picture(args.pipeline_frame, IMAGES / "pipeline.png")
    if args.only in (None, "demo"):
        demo_view(args.demo_frame, IMAGES / "demo_view.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
