"""Accuracy on the synthetic world (slow): IoU, shadows, lost limbs, recovery after the lighting step."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.harness import seg_metrics as sm
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import Segmenter

pytestmark = pytest.mark.slow


def _run(world, *, every: int = 1):
    seg = Segmenter(world.rig, SegmentConfig())
    scores, events = [], []
    for i in range(world.n_frames):
        if i % every == 0 or i < 60:
            images, truth = world.render(i)
        else:
            images, truth = world.frame(i), None
        masks = seg.apply(images)
        if truth is not None and truth.player_present:
            scores.append(sm.frame_scores(masks, truth))
            events.append((i, truth.events))
        elif truth is not None:
            events.append((i, truth.events))
    return scores, events


@pytest.mark.parametrize("subject", ["woman", "man", "broad_man"])
def test_scripted_poses_iou_shadows_and_limbs(subject):
    from bodypad.synthetic import World

    world = World(subject, motion="poses", seconds=7.0)   # 2 s empty scene, then key poses
    scores, _ = _run(world, every=3)
    s = sm.summarise(scores)
    assert s["segmentation_views"] > 100
    # regression guards a little under what eval measures (docs/segmentation.md): IoU 0.94-0.95, shadows ~2 %
    assert s["segmentation_iou"] >= 0.93, s
    assert s["segmentation_shadow_fraction"] <= 0.025, s
    assert s["segmentation_lost_part_views"] == 0, s


def test_iou_recovers_after_the_lighting_step():
    """Scored on the masks the pipeline carves: after the cross-view shadow check (a dimmed frame is a
    'shadow' of its background until the gain catches up, and the check must not put that back)."""
    from bodypad.camera import CameraGroup
    from bodypad.models.config.carve import CarveConfig
    from bodypad.pipeline.carve import Carver, default_grid
    from bodypad.synthetic import World

    world = World("man", motion="poses", seconds=8.0, scenario=("empty_start", "lighting_step:5"))
    cfg = SegmentConfig()
    seg = Segmenter(world.rig, cfg)
    carver = Carver(CameraGroup.from_rig(world.rig), default_grid(world.rig, CarveConfig()), CarveConfig())
    after = []
    step = None
    for i in range(world.n_frames):
        images, truth = world.render(i) if i >= 115 else (world.frame(i), None)
        masks = seg.apply(images)
        if truth is None:
            continue
        masks, _ = carver.rescue_shadows(masks, [seg.last_shadow(c) for c in range(len(masks))], cfg.shadow)
        if "lighting_step" in truth.events:
            step = i
        if step is not None and truth.player_present:
            after.append((i - step, sm.iou_views(masks, truth)))
    assert step is not None
    assert any(d <= 50 and iou > 0.9 for d, iou in after)
    late = [iou for d, iou in after if d >= 50]
    assert late and float(np.mean(late)) > 0.9


def test_a_player_standing_still_for_30_s_stays_segmented():
    """Default adaptation (no adapt_rate=0 workaround): 750 frames of one held pose are not learnt as background."""
    from bodypad.synthetic import World
    from bodypad.synthetic.motion import Phase

    world = World("man", motion=[Phase("arms_down", hold_s=31.0)], cameras=2, size=(320, 240), seconds=33.0,
                  scenario=("empty_start:2",))
    seg = Segmenter(world.rig, SegmentConfig())
    present = world.truth_present()
    first_in = int(np.argmax(present))
    assert world.n_frames - first_in >= 750
    ious = []
    for i in range(world.n_frames):
        if i in (first_in + 50, world.n_frames - 1):
            images, truth = world.render(i)
            ious.append(sm.iou_views(seg.apply(images), truth))
        else:
            seg.apply(world.frame(i))
    assert ious[0] > 0.9
    assert ious[-1] > 0.9 and ious[-1] > ious[0] - 0.03, ious
