"""Segmentation alone over a whole synthetic session (docs/segmentation.md, *Long sessions*).

Reports the mean IoU against the true masks, the worst view-frame, the view-frames under 0.8, the shadow
fraction, the view-frames with a limb lost, and the mean IoU of every 250-frame window (a slow drift shows
there). Usage::

    python docs/segmentation_long.py SUBJECT OUT.json [field=value ...] [--size WxH] [--seconds S] [--scenario A,B]

``field=value`` overrides a ``SegmentConfig`` field (e.g. ``hidden_noise=0``, ``var_min=16.0``;
``shadow.cross_view=0`` for a nested one). The masks are scored as the pipeline carves them: after the
cross-view shadow check (``Carver.rescue_shadows`` on the default 20 mm grid) when ``shadow.cross_view`` is
on; the same scores without it are reported beside (``before_cross_view``), from the same run.
"""
import json, sys, time
import numpy as np
from bodypad.synthetic import World
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import Segmenter
from bodypad.pipeline.carve import Carver, default_grid
from bodypad.camera import CameraGroup
from bodypad.models.config.carve import CarveConfig
from bodypad.harness import seg_metrics as sm

args = sys.argv[1:]
subject, out = args[0], args[1]
kw, size, seconds, scen = {}, (640, 480), None, None
i = 2
while i < len(args):
    a = args[i]
    if a == "--size": size = tuple(int(x) for x in args[i+1].split("x")); i += 2; continue
    if a == "--seconds": seconds = float(args[i+1]); i += 2; continue
    if a == "--scenario": scen = tuple(args[i+1].split(",")); i += 2; continue
    k, v = a.split("="); val = float(v) if "." in v else int(v); i += 1
    *path, leaf = k.split("."); d = kw
    for part in path: d = d.setdefault(part, {})
    d[leaf] = val
wk = dict(subject=subject, size=size, seconds=seconds)
if scen: wk["scenario"] = scen
world = World(**wk)
cfg = SegmentConfig.model_validate(kw)
seg = Segmenter(world.rig, cfg)
sc = cfg.shadow
carver = Carver(CameraGroup.from_rig(world.rig), default_grid(world.rig, CarveConfig()), CarveConfig()) if sc.cross_view else None
ious, shadows, lost, frames = [], [], 0, []
raw = {"iou": [], "shadow": [], "lost": 0}
given, lost_at = 0, []
t0 = time.time()
for f in range(world.n_frames):
    images, truth = world.render(f)
    masks = seg.apply(list(images))
    raw_masks = masks
    if carver is not None:
        masks, n = carver.rescue_shadows(masks, [seg.last_shadow(c) for c in range(len(masks))], sc)
        given += n
    if truth.player_present:
        s = sm.frame_scores(masks, truth)
        for v, q, sh, lo in zip(s["views"], s["iou"], s["shadow"], s["lost"]):
            ious.append(q); shadows.append(sh); frames.append(f); lost += bool(lo)
            if lo: lost_at.append((f, int(v), [int(x) for x in lo]))
        if carver is not None:
            s = sm.frame_scores(raw_masks, truth)
            raw["iou"] += s["iou"]; raw["shadow"] += s["shadow"]; raw["lost"] += sum(bool(lo) for lo in s["lost"])
    if f % 500 == 0:
        print(f, world.n_frames, round(time.time() - t0), np.mean(ious) if ious else None, file=sys.stderr, flush=True)
ious, frames = np.array(ious), np.array(frames)
win = {}
for w0 in range(0, world.n_frames, 250):
    sel = (frames >= w0) & (frames < w0 + 250)
    if sel.any(): win[w0] = round(float(ious[sel].mean()), 4)
r = {"subject": subject, "overrides": kw, "size": size, "n_frames": world.n_frames, "iou": round(float(ious.mean()), 4),
     "min": round(float(ious.min()), 3), "bad_lt_0.8": int((ious < 0.8).sum()), "shadow": round(float(np.mean(shadows)), 4),
     "lost_view_frames": lost, "lost_at": lost_at[:20], "windows": win, "seconds": round(time.time() - t0)}
if carver is not None:
    r["cross_view_pixels_given_back"] = given
    r["before_cross_view"] = {"iou": round(float(np.mean(raw["iou"])), 4), "shadow": round(float(np.mean(raw["shadow"])), 4),
                              "lost_view_frames": raw["lost"]}
json.dump(r, open(out, "w"), indent=1); print(json.dumps({k: v for k, v in r.items() if k != "windows"}))
