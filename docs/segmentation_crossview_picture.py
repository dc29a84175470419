"""Picture of the cross-view shadow check on the broad man's occluded knee (docs/segmentation.md, step 7).

Runs the pipeline over the broad man's session up to frame 1441 and draws view 2 round his knees, 3×:
grey = the mask before the check, yellow = pixels the check gave back, red = the true outline, magenta dots
= true pixels of the left lower leg that the final mask misses. Usage::

    python docs/segmentation_crossview_picture.py [OUT.png] [FRAME] [VIEW]
"""
import sys

import cv2
import numpy as np

from bodypad.capture.backend import FrameSet
from bodypad.harness import seg_metrics as sm
from bodypad.models.config import PadConfig
from bodypad.pipeline.run import Pipeline
from bodypad.synthetic import World

out = sys.argv[1] if len(sys.argv) > 1 else "docs/images/segmentation_broad_man_knee_crossview.png"
frame = int(sys.argv[2]) if len(sys.argv) > 2 else 1441
view = int(sys.argv[3]) if len(sys.argv) > 3 else 2
world = World(subject="broad_man", size=(640, 480), seconds=frame / 25 + 0.2)
pipe = Pipeline(world.rig, PadConfig(), processes=0)
for f in range(frame + 1):
    images, truth = world.render(f)
    seg = pipe.segment(FrameSet(index=f, t=truth.t, images=tuple(images)))
    before = seg.masks[view].copy()
    res = pipe.finish(seg)
pipe.close()
after = np.asarray(res.masks[view], bool)
true = truth.player_masks[view]
labels = truth.part_labels[view]
print("lost parts before", sm.lost_parts(before, labels), "after", sm.lost_parts(after, labels),
      "given back", int((after & ~before).sum()), "of them true body", int((after & ~before & true).sum()))
img = images[view].copy()
img[before] = (0.5 * img[before] + 0.5 * np.array([160, 160, 160])).astype(np.uint8)
img[after & ~before] = (0, 230, 255)
cnt, _ = cv2.findContours(true.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
ys, xs = np.nonzero(true)
x0, x1 = max(0, xs.min() - 10), min(img.shape[1], xs.max() + 10)
y0, y1 = max(0, int(ys.min() + 0.45 * (ys.max() - ys.min()))), min(img.shape[0], ys.max() + 10)
big = cv2.resize(img[y0:y1, x0:x1], None, fx=3, fy=3, interpolation=cv2.INTER_NEAREST)
for c in cnt:
    cv2.polylines(big, [((c.reshape(-1, 2) - [x0, y0]) * 3 + 1).astype(np.int32)], True, (0, 0, 255), 1)
missed = np.isin(labels, sm.lost_parts(before, labels)) & ~after
for y, x in zip(*np.nonzero(missed[y0:y1, x0:x1])):
    cv2.circle(big, (int(x) * 3 + 1, int(y) * 3 + 1), 1, (255, 0, 255), -1)
cv2.imwrite(out, big)
print("written", out)
