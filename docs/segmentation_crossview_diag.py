"""What the cross-view shadow check gives back, classified against the synthetic truth (docs/segmentation.md, step 7).

Segments the first N frames of a subject's scripted session and, every K-th frame, runs the check's
candidate search by hand with no height and no own-colour rule (``Segmenter`` with
``shadow.cross_view_max_ratio`` = 1.2), so that each rule's effect can be read off: for every pixel
that would be given back, whether it is true body, true shadow or other background, the height of its
supporting voxels, its distance to the mask and its own brightness ratio to the background. Usage::

    python docs/segmentation_crossview_diag.py SUBJECT N K      # e.g. broad_man 1450 10, man 1000 10
"""
import sys

import cv2
import numpy as np

from bodypad.camera import CameraGroup
from bodypad.models.config.carve import CarveConfig
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.carve import Carver, _cull, _expand, _near_mask, default_grid
from bodypad.pipeline.segment import Segmenter
from bodypad.synthetic import World

subj, N, every = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
world = World(subject=subj, size=(640, 480), seconds=N / 25 + 0.1)
seg = Segmenter(world.rig, SegmentConfig.model_validate({"shadow": {"cross_view_max_ratio": 1.2}}))
carver = Carver(CameraGroup.from_rig(world.rig), default_grid(world.rig, CarveConfig()), CarveConfig())
lut = carver.lut
rows = []  # (is body, is shadow, support z max, distance to mask px, own brightness ratio)
for f in range(N):
    images, truth = world.render(f)
    masks = seg.apply(list(images))
    if f % every or f < 100 or not truth.player_present:
        continue
    ms = carver._check(masks)
    stack = np.concatenate([m.reshape(-1) for m in ms] + [np.zeros(1, np.uint8)])
    carver.carve(masks)  # brings the carver's per-voxel thresholds up to date with the cameras present
    for v in range(len(ms)):
        sh = seg.last_shadow(v)
        if sh is None:
            continue
        t = lut.tables[v]
        p = _near_mask(ms[v], sh, 4.0)
        if len(p) == 0:
            continue
        ids = _expand(t.indptr, t.voxels, p)
        need = np.maximum(carver._thr.take(ids) - 1, 2).astype(np.int8)
        others = [c for c in range(len(ms)) if c != v]
        ok, _ = _cull(others, need, None, lambda c, sel: stack.take(
            lut.pix[c].take(ids if sel is None else ids.take(sel))).view(np.int8))
        if len(ok) == 0:
            continue
        _, cen = lut.ijk_and_centres(ids.take(ok).astype(np.int64))
        ends = np.cumsum(t.indptr.take(p + 1) - t.indptr.take(p))
        pix = p.take(np.searchsorted(ends, ok, side="right"))
        dist = cv2.distanceTransform((ms[v] == 0).astype(np.uint8), cv2.DIST_L2, 3).reshape(-1)
        vw = seg._views[v]
        raw = images[v].reshape(-1, 3).astype(np.float32) / vw.gain[None, :]
        bg = vw.background.reshape(-1, 3).astype(np.float32)
        tb, ts = truth.player_masks[v].reshape(-1), truth.shadow_masks[v].reshape(-1)
        for q in np.unique(pix):
            z = cen[pix == q, 2]
            ratio = float((raw[q] * bg[q]).sum() / max(1.0, (bg[q] * bg[q]).sum()))
            rows.append((bool(tb[q]), bool(ts[q]) and not tb[q], float(z.max()), float(dist[q]), ratio))
r = np.array(rows, dtype=float)
kinds = {"body": r[:, 0] == 1, "shadow": r[:, 1] == 1, "other": (r[:, 0] == 0) & (r[:, 1] == 0)}
print(f"{subj}: {len(r)} pixels would come back with no height and no colour rule")
for name, sel in kinds.items():
    if not sel.any():
        continue
    hi = sel & (r[:, 2] >= 0.4)
    print(f"  {name:6s} {int(sel.sum()):7d}  support z max p10/50/90 {np.round(np.percentile(r[sel, 2], [10, 50, 90]), 2)}"
          f"  z >= 0.4 m: {int(hi.sum())}, and own ratio <= 0.9 / 0.95 / 0.97:"
          f" {[int((hi & (r[:, 4] <= a)).sum()) for a in (0.9, 0.95, 0.97)]}")
