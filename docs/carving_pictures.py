"""Pictures of a carved synthetic player for docs/carving.md: three orthographic projections.

    python docs/carving_pictures.py [--frame N] [--voxel-mm 20]

Carves the synthetic world's true silhouettes of one frame (4 cameras,
640×480) with the default carver and draws the hull seen from the player's
front, their left side and above (views along the world axes nearest to the
player's facing), shaded by depth (near = bright), each voxel exactly 4 × 4
pixels, with the true skeleton on top in red so that a misplaced or missing
limb shows.
Writes docs/images/hull_front.png, hull_side.png, hull_top.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
IMAGES = HERE / "images"

#: views in the player's frame: (name, horizontal, vertical, depth) as "f" (facing), "l" (player's left), "z"
VIEWS = (("front", "-l", "z", "f"), ("side", "f", "z", "l"), ("top", "-l", "f", "z"))
BONES = ((0, 1), (1, 2), (1, 3), (3, 4), (4, 5), (1, 6), (6, 7), (7, 8), (2, 9), (9, 10), (10, 11),
         (2, 12), (12, 13), (13, 14))


def player_axes(joints: np.ndarray) -> dict[str, tuple[int, int]]:
    """World axis (index, sign) nearest to the player's facing ("f") and left ("l") directions; "z" is up."""
    left = joints[3] - joints[6]  # left shoulder − right shoulder
    facing = np.cross(left, [0.0, 0.0, 1.0])
    a = int(np.argmax(np.abs(facing[:2])))
    f = (a, int(np.sign(facing[a])))
    l_axis = 1 - a
    l_sign = int(np.sign(np.cross([0.0, 0.0, 1.0], np.eye(3)[a] * f[1])[l_axis]))
    return {"f": f, "l": (l_axis, l_sign), "z": (2, 1)}


def _axis(spec: str, axes: dict[str, tuple[int, int]]) -> tuple[int, int]:
    a, s = axes[spec.lstrip("-")]
    return a, -s if spec.startswith("-") else s


def projection(ijk: np.ndarray, h: tuple[int, int], v: tuple[int, int], d: tuple[int, int], *,
               px: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Depth-shaded orthographic view of voxels (M, 3) int → (BGR image, (M, 2) pixel of each voxel's corner).

    ``h``, ``v``, ``d``: (world axis, sign) of the image's right, up and towards-the-viewer directions.
    Voxel (i, j, k) covers exactly ``px`` × ``px`` pixels: no gaps, no overlaps.
    """
    lo, hi = ijk.min(axis=0), ijk.max(axis=0)
    x = (ijk[:, h[0]] - lo[h[0]]) if h[1] > 0 else (hi[h[0]] - ijk[:, h[0]])
    y = (hi[v[0]] - ijk[:, v[0]]) if v[1] > 0 else (ijk[:, v[0]] - lo[v[0]])
    depth = d[1] * ijk[:, d[0]].astype(float)
    W, H = int(x.max()) + 1, int(y.max()) + 1
    near = np.full((H, W), -np.inf)
    np.maximum.at(near, (y, x), depth)
    seen = np.isfinite(near)
    img = np.full((H, W, 3), 30, np.uint8)
    dmin, dmax = near[seen].min(), near[seen].max()
    shade = 80 + 175 * (near[seen] - dmin) / max(dmax - dmin, 1e-9)
    img[seen] = np.stack([shade, shade * 0.95, shade * 0.8], axis=1).astype(np.uint8)
    img = np.repeat(np.repeat(img, px, axis=0), px, axis=1)
    return img, np.stack([x, y], axis=1)


def draw_skeleton(img: np.ndarray, joints: np.ndarray, grid, ijk: np.ndarray, h: tuple[int, int],
                  v: tuple[int, int], *, px: int = 4) -> None:
    """The true skeleton in the same pixels as :func:`projection` (voxel units → pixels)."""
    lo, hi = ijk.min(axis=0), ijk.max(axis=0)
    g = (joints - np.asarray(grid.lo)) / grid.voxel_m - 0.5  # continuous voxel index of each joint
    x = (g[:, h[0]] - lo[h[0]]) if h[1] > 0 else (hi[h[0]] - g[:, h[0]])
    y = (hi[v[0]] - g[:, v[0]]) if v[1] > 0 else (g[:, v[0]] - lo[v[0]])
    pts = [(int((a + 0.5) * px), int((b + 0.5) * px)) for a, b in zip(x, y)]
    for a, b in BONES:
        cv2.line(img, pts[a], pts[b], (40, 40, 230), 2, cv2.LINE_AA)
    for p in pts:
        cv2.circle(img, p, 4, (40, 40, 230), -1, cv2.LINE_AA)


def make(frame: int, voxel_m: float, out_dir: Path) -> list[Path]:
    from bodypad.models.config.carve import CarveConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.carve import Carver
    from bodypad.synthetic import World

    world = World("man", motion="session", seconds=frame / 25.0 + 1.0)
    truth = world.truth(frame)
    lo, hi = world.play_volume
    grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=voxel_m)
    hull = Carver(world.cameras, grid, CarveConfig(voxel_m=voxel_m)).carve(truth.player_masks)
    axes = player_axes(truth.joints)
    names = "xyz"
    written = []
    out_dir.mkdir(parents=True, exist_ok=True)
    px = 4
    for name, hs, vs, ds in VIEWS:
        h, v, d = _axis(hs, axes), _axis(vs, axes), _axis(ds, axes)
        img, _ = projection(hull.indices, h, v, d, px=px)
        margin = 12
        img = cv2.copyMakeBorder(img, margin, margin, margin, margin, cv2.BORDER_CONSTANT, value=(30, 30, 30))
        draw_skeleton(img[margin:-margin, margin:-margin], truth.joints, grid, hull.indices, h, v, px=px)
        axis_txt = lambda a: ("-" if a[1] < 0 else "+") + names[a[0]]  # noqa: E731
        label = f"{name}: right {axis_txt(h)}, up {axis_txt(v)} | {len(hull)} voxels, {voxel_m * 1000:.0f} mm"
        canvas = np.full((img.shape[0] + 28, max(img.shape[1], 380), 3), 30, np.uint8)
        canvas[:28] = 255
        canvas[28:, :img.shape[1]] = img
        cv2.putText(canvas, label, (6, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
        bar = int(round(0.5 / voxel_m * px))  # a 0.5 m scale bar
        y = canvas.shape[0] - 8
        cv2.line(canvas, (8, y), (8 + bar, y), (255, 255, 255), 2)
        cv2.putText(canvas, "0.5 m", (14 + bar, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                    cv2.LINE_AA)
        path = out_dir / f"hull_{name}.png"
        cv2.imwrite(str(path), canvas)
        written.append(path)
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frame", type=int, default=100, help="session frame (default 100: T-pose)")
    ap.add_argument("--voxel-mm", type=float, default=20.0)
    args = ap.parse_args()
    for p in make(args.frame, args.voxel_mm / 1000.0, IMAGES):
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
