"""The woman's Y-pose hull from the TRUE masks, voxels > 15 cm from every true bone in blue (docs/fitting.md).

    python docs/hull_phantom_picture.py   # writes docs/images/hull_phantom_ypose.png

Blue includes what is really there but off the bones (hair, the skirt); the long diagonal strip in the
side view at frame 438 is not: it is where the raised arms' viewing cones of different cameras
intersect (a visual-hull phantom), and the fitter follows it.
"""
import sys, numpy as np, cv2
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
import fitting_pictures as fp
from bodypad.synthetic import World
from bodypad.models.config import PadConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.carve import Carver
from bodypad.camera import CameraGroup
world = World(subject="woman", motion="session")
lo, hi = world.play_volume
grid = VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.02)
carver = Carver(CameraGroup.from_rig(world.rig), grid, PadConfig().carve)
rows = []
for i in (434, 438):
    tr = world.truth(i)
    hull = carver.carve(tr.player_masks)
    pts = np.asarray(hull.centres); tj = np.asarray(tr.joints)
    # distance of each voxel to the true skeleton's bones: far ones are phantoms
    from bodypad.models.skeleton import BONES, JOINT_INDEX as J
    d = np.full(len(pts), np.inf)
    for a, b in BONES.values():
        A, B = tj[J[a]], tj[J[b]]; ab = B - A; t = np.clip(((pts - A) @ ab) / max(ab @ ab, 1e-9), 0, 1)
        d = np.minimum(d, np.linalg.norm(pts - (A + t[:, None] * ab), axis=1))
    lab = np.where(d > 0.15, 3, -1).astype(np.int8)   # red-ish = > 15 cm from any true bone
    print(i, "voxels", len(pts), "far >15cm", int((d > 0.15).sum()), "far >25cm", int((d > 0.25).sum()))
    c = np.array([0, 0, 1.1])
    rows.append(np.hstack([fp.voxel_view(pts, lab, tj, tj, np.array([0, 1., 0]), np.array([0, 0, 1.]), c, f"{i} true-mask hull front"),
                           fp.voxel_view(pts, lab, tj, tj, np.array([1., 0, 0]), np.array([0, 0, 1.]), c, f"{i} side")]))
out = __import__("pathlib").Path(__file__).resolve().parent / "images" / "hull_phantom_ypose.png"
cv2.imwrite(str(out), np.vstack(rows))
print(out)
