"""The region-of-interest path: same masks as the whole-frame path, per-camera calls, the ROI geometry."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from bodypad.harness.seg_metrics import iou
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import RegionExtractor, Segmenter
from bodypad.pipeline.segment_roi import active_tiles, near_inactive, roi_box
from bodypad.plugins import make_plugin_manager

from .scenes import background, noisy, one_camera_rig, paint, player_mask

SHIRT = (40, 170, 60)


@pytest.fixture(scope="module")
def registry():
    return make_plugin_manager()


@pytest.fixture(scope="module")
def walking():
    """A moving player on the synthetic world: 2 views at 320×240, 1 s empty, then T-pose and walking."""
    from bodypad.synthetic import World

    world = World("man", motion="locomotion", cameras=2, size=(320, 240), seconds=5.0, scenario=("empty_start:1",))
    frames, truth = [], []
    for i in range(world.n_frames):
        images, t = world.render(i)
        frames.append(images)
        truth.append(t)
    return world, frames, truth


def test_roi_path_gives_the_whole_frame_masks(walking, registry):
    world, frames, truth = walking
    plain = Segmenter(world.rig, SegmentConfig(roi={"enabled": False}), registry)
    fast = Segmenter(world.rig, SegmentConfig(), registry)
    differing = 0
    scored = []
    for fs, t in zip(frames, truth):
        before = [fast.path_counts(c)["roi"] for c in range(2)]
        a, b = plain.apply(fs), fast.apply(fs)
        for c in range(2):
            if fast.path_counts(c)["roi"] > before[c]:          # this view went through the ROI path
                differing += int(np.count_nonzero(a[c] != b[c]))
                if t.player_present:
                    scored.append(iou(b[c], t.player_masks[c]))
    roi_views = sum(fast.path_counts(c)["roi"] for c in range(2))
    assert roi_views >= 0.6 * 2 * len(frames), [fast.path_counts(c) for c in range(2)]
    # Per-pixel model (MOG2 tiles), neighbours read for the blur, the mask kept away from what was not
    # looked at: the same pixels as the plain path, exactly.
    assert differing == 0
    assert np.mean(scored) > 0.9


def _learnt(registry, seed: int):
    seg = Segmenter(one_camera_rig(1), SegmentConfig(), registry)
    rng = np.random.default_rng(seed)
    bg = background(seed)
    for _ in range(30):
        seg.apply([noisy(bg, rng)])
    return seg, bg, rng


def test_a_player_leaving_the_roi_is_reacquired_on_the_whole_frame(registry):
    seg, bg, rng = _learnt(registry, 0)
    for x in (100, 100, 100, 230):                            # a jump of 130 px: far outside the region
        body = player_mask(x=x)
        mask = seg.apply([noisy(paint(bg, body, SHIRT), rng)])[0]
    assert iou(mask, body) > 0.8
    assert seg.path_counts(0)["redo"] >= 1


def test_a_hint_box_extends_the_region(registry):
    seg, bg, rng = _learnt(registry, 1)
    seg.apply([noisy(paint(bg, player_mask(x=100), SHIRT), rng)])
    seg.apply([noisy(paint(bg, player_mask(x=100), SHIRT), rng)])
    body = player_mask(x=200)
    redo = seg.path_counts(0)["redo"]
    mask = seg.apply_one(0, noisy(paint(bg, body, SHIRT), rng), roi=(140, 40, 260, 200))
    assert iou(mask, body) > 0.8
    assert seg.path_counts(0)["redo"] == redo                 # found inside the hinted region: no second pass


def test_apply_one_per_camera_from_threads_matches_apply(registry):
    rng = np.random.default_rng(2)
    bgs = [background(s) for s in range(4)]
    seq = [[noisy(paint(bg, player_mask(x=120 + 3 * i), SHIRT) if i >= 30 else bg, rng) for bg in bgs]
           for i in range(45)]
    serial = Segmenter(one_camera_rig(4), SegmentConfig(), registry)
    want = [serial.apply(fs) for fs in seq]
    par = Segmenter(one_camera_rig(4), SegmentConfig(), registry)
    got = [[None] * 4 for _ in seq]

    def run(c):
        for i, fs in enumerate(seq):
            got[i][c] = par.apply_one(c, fs[c])

    threads = [threading.Thread(target=run, args=(c,)) for c in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(len(seq)):
        for c in range(4):
            assert np.array_equal(got[i][c], want[i][c]), (i, c)


def test_mog2_is_a_region_extractor_and_tiles_equal_one_model(registry):
    import cv2

    cfg = SegmentConfig()
    ext = registry.foreground_factory("mog2")(None, cfg)
    assert isinstance(ext, RegionExtractor)
    one = cv2.createBackgroundSubtractorMOG2(history=cfg.history, varThreshold=cfg.var_threshold, detectShadows=False)
    one.setNMixtures(cfg.mixtures)
    rng = np.random.default_rng(3)
    bg = background(4)
    for i in range(20):
        img = noisy(bg, rng)
        assert np.array_equal(ext.apply(img, learning_rate=0.05), one.apply(img, learningRate=0.05))
    img = noisy(paint(bg, player_mask(), SHIRT), rng)
    whole = one.apply(img, learningRate=0)
    t = ext.tile
    region = ext.apply_region(img[t:4 * t, 2 * t:], 2 * t, t, learning_rate=0)
    assert np.array_equal(region, whole[t:4 * t, 2 * t:])
    assert np.array_equal(ext.background(), one.getBackgroundImage())
    with pytest.raises(ValueError, match="tile grid"):
        ext.apply_region(img[5:40, 5:40], 5, 5, learning_rate=0)


def test_mog2_takes_its_variance_floor_from_the_config(registry):
    # segment.var_min is MOG2's setVarMin: a higher floor makes a pixel that barely changed stay background.
    bg = np.full((64, 64, 3), 120, np.uint8)
    step = bg.copy()
    step[:, :32] += 6                     # 6 levels brighter: outside a variance-4 Gaussian, inside a 25 one
    out = {}
    for vmin in (4.0, 25.0):
        ext = registry.foreground_factory("mog2")(None, SegmentConfig(var_min=vmin))
        for i in range(40):
            ext.apply(bg, learning_rate=0.05)
        out[vmin] = ext.apply(step, learning_rate=0)[:, :32].mean() / 255
    assert out[4.0] > 0.9 and out[25.0] < 0.1, out


def test_roi_geometry():
    assert roi_box((100, 50, 160, 300), 40, 48, (640, 480), 0.6) == (48, 0, 240, 384)
    assert roi_box((0, 0, 600, 470), 10, 32, (640, 480), 0.6) is None          # nearly the whole frame
    last = np.zeros((240, 320), np.uint8)
    last[100:140, 150:160] = 255
    region, act = active_tiles(last, (150, 100, 160, 140), None, 8, 32, (320, 240), 0.6)
    assert region == (128, 64, 192, 160) and act.all()
    # an L-shaped mask: the tile away from both arms is not worked on
    last[:] = 0
    last[40:200, 40:50] = 255
    last[190:200, 40:200] = 255
    region, act = active_tiles(last, (40, 40, 200, 200), None, 4, 32, (320, 240), 0.9)
    assert region[0] == 32 and not act[0, -1] and act[-1, -1]
    crop = last[region[1]:region[3], region[0]:region[2]]
    assert not near_inactive(crop, region, act, 32, (320, 240), 3)
    m = crop.copy()
    m[2:6, -40:-34] = 255                                     # next to an inactive tile
    assert near_inactive(m, region, act, 32, (320, 240), 3)
