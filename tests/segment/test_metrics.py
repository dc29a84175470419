"""seg_metrics: the pure functions eval and bench call."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bodypad.harness import seg_metrics as sm


@dataclass
class FakeTruth:
    player_masks: list
    shadow_masks: list
    part_labels: list
    camera_dark: tuple = ()


def _box(y0, y1, x0, x1, shape=(50, 60)):
    m = np.zeros(shape, bool)
    m[y0:y1, x0:x1] = True
    return m


def test_iou_and_shadow_fraction():
    t = _box(10, 30, 10, 30)
    assert sm.iou(t, t) == 1.0
    assert sm.iou(np.zeros_like(t), np.zeros_like(t)) == 1.0
    assert abs(sm.iou(_box(10, 30, 10, 20), t) - 0.5) < 1e-9
    shadow = _box(30, 40, 10, 30)
    mask = t | _box(30, 35, 10, 30)          # half the shadow labelled foreground
    assert abs(sm.shadow_fraction(mask, shadow, t) - 100 / 400) < 1e-9


def test_lost_parts_only_counts_visible_parts():
    labels = np.full((50, 60), -1, np.int8)
    labels[10:30, 10:30] = 3                 # torso, 400 px
    labels[10:14, 30:50] = 5                 # an arm, 80 px
    labels[40, 40] = 7                       # a hand of 1 px: not visible enough to judge
    mask = labels == 3
    assert sm.lost_parts(mask, labels) == [5]
    assert sm.lost_parts(labels >= 0, labels) == []


def test_frame_scores_skip_views_without_player_and_dark_ones():
    t = _box(10, 30, 10, 30)
    empty = np.zeros_like(t)
    labels = np.where(t, 3, -1).astype(np.int8)
    truth = FakeTruth([t, empty, t], [empty] * 3, [labels, labels, labels], camera_dark=(False, False, True))
    s = sm.frame_scores([t, None, None], truth)
    assert s["views"] == [0] and s["iou"] == [1.0] and s["lost"] == [[]]
    s = sm.frame_scores([None, None, t], FakeTruth([t, empty, t], [empty] * 3, [labels] * 3))
    assert s["views"] == [0, 2] and s["iou"] == [0.0, 1.0] and s["lost"][0] == [3]
    out = sm.summarise([s])
    assert out["segmentation_iou"] == 0.5 and out["segmentation_lost_part_views"] == 1
    assert out["segmentation_lost_limb_views"] == 0          # label 3 is the torso, not a limb


def test_joint_hits_and_body_area():
    m = _box(10, 30, 10, 30)
    uv = np.array([[20.0, 20.0], [5.0, 5.0], [np.nan, 1.0], [100.0, 20.0]])
    np.testing.assert_array_equal(sm.joint_hits(m, uv), [True, False, False, False])
    np.testing.assert_array_equal(sm.in_frame(uv, (60, 50)), [True, True, False, False])
    area = sm.body_area((60, 50), [(np.array([10.0, 25.0]), np.array([50.0, 25.0]), 5.0, 5.0)])
    assert abs(area - (40 * 11 + np.pi * 25)) < 0.15 * area   # a capsule: rectangle plus two half discs


def test_bench_segment_reports_ms_per_view():
    class Seg:
        def apply(self, images):
            return [np.zeros(im.shape[:2], bool) for im in images]

    frames = [[np.zeros((48, 64, 3), np.uint8)] * 2 for _ in range(8)]
    out = sm.bench_segment(Seg, frames, warmup=2)
    assert out["views"] == 2 and out["pixels"] == 48 * 64
    assert out["segment_ms_per_view"] >= 0 and abs(out["segment_ms_per_set"] - 2 * out["segment_ms_per_view"]) < 1e-9
