"""The Segmenter on small synthetic scenes: learning, shadows, distractors, freeze / relearn, lighting, errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from bodypad.errors import BodypadInputError
from bodypad.harness.seg_metrics import iou
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import ForegroundExtractor, Segmenter, estimate_gain, work_size
from bodypad.plugins import make_plugin_manager

from .scenes import background, noisy, one_camera_rig, paint, player_mask

SHIRT = (40, 170, 60)


@pytest.fixture(scope="module")
def registry():
    return make_plugin_manager()


def _learnt(registry, n: int = 30, *, config: SegmentConfig | None = None, cams: int = 1, seed: int = 0):
    seg = Segmenter(one_camera_rig(cams), config or SegmentConfig(), registry)
    rng = np.random.default_rng(seed)
    bg = background(seed)
    for _ in range(n):
        seg.apply([noisy(bg, rng) for _ in range(cams)])
    return seg, bg, rng


def test_bundled_extractors_are_registered_and_satisfy_the_protocol(registry):
    assert {"mog2", "clip_mode"} <= set(registry.foreground)
    cfg = SegmentConfig()
    for name in ("mog2", "clip_mode"):
        ext = registry.foreground_factory(name)(None, cfg)
        assert isinstance(ext, ForegroundExtractor)


def test_player_found_shadow_and_distractor_dropped(registry):
    seg, bg, rng = _learnt(registry)
    body = player_mask()
    img = paint(bg, body, SHIRT)
    shadow = np.zeros_like(body)
    shadow[186:200, 150:230] = True                       # cast on the floor beside the feet
    img[shadow] = (bg[shadow] * 0.6).astype(np.uint8)
    distractor = np.zeros_like(body)
    distractor[30:60, 10:40] = True                       # something far off at the edge of the view
    img = paint(img, distractor, (200, 40, 200))
    mask = seg.apply([noisy(img, rng)])[0]
    assert mask.dtype == bool and mask.shape == body.shape
    assert iou(mask, body) > 0.85
    assert np.count_nonzero(mask & shadow & ~body) < 0.02 * body.sum()
    assert not (mask & distractor).any()
    removed = seg.last_shadow(0)  # what the shadow test took out, for the pipeline's cross-view check
    assert removed is not None and removed.shape == body.shape and removed.dtype == bool
    # the shadow pixels the cross-view check may give back (within its 4-px band of the mask) are all there...
    band = cv2.dilate(mask.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (9, 9))) > 0
    reach = shadow & band & ~mask
    assert not (removed & mask).any() and reach.sum() > 50 and (removed & reach).sum() > 0.8 * reach.sum()
    # ...and nothing farther from the mask than the band and a small margin, nor anything but shadow and the
    # blurred rim round the body (the pre-blur mixes edge colours): the far end of the shadow is not sent
    margin = cv2.dilate(mask.astype(np.uint8), np.ones((15, 15), np.uint8)) > 0
    near = cv2.dilate((shadow | body).astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    assert not (removed & ~(margin & near)).any() and not (removed & shadow & ~margin).any()
    assert (shadow & ~margin).sum() > 100  # the test means something: part of the shadow is out of reach
    off = Segmenter(one_camera_rig(), SegmentConfig.model_validate({"shadow": {"cross_view": False}}), registry)
    off.apply([bg])
    assert off.last_shadow(0) is None  # not kept when nothing will use it


def test_still_player_is_not_absorbed(registry):
    seg, bg, rng = _learnt(registry)
    body = player_mask()
    img = paint(bg, body, SHIRT)
    first = seg.apply([noisy(img, rng)])[0]
    for _ in range(150):                                   # 6 s standing still at 25 fps
        last = seg.apply([noisy(img, rng)])[0]
    assert iou(last, body) > 0.8 and iou(last, first) > 0.9


def test_player_standing_still_stays_while_a_larger_person_walks_away_beside_them(registry):
    # issue 11 (scenario intruder): someone nearer the camera than the player walks past and away; when
    # their regions split, the larger one (theirs) seeds, and the player must not vanish from the view
    seg, bg, rng = _learnt(registry)
    body = player_mask(x=200)                                  # arms reach x = 150 … 250
    seg.apply([noisy(paint(bg, body, SHIRT), rng)])
    for k in range(30):
        other = np.zeros_like(body)
        x0 = 100 - 4 * k                                       # starts 10 px from the player's hand
        other[20:230, max(0, x0):max(0, x0 + 45)] = True       # ~2.5× the player's area, walking left
        img = paint(paint(bg, body, SHIRT), other, (170, 60, 40))
        mask = seg.apply([noisy(img, rng)])[0]
        assert iou(mask & ~other, body) > 0.85, k


def test_freeze_stops_learning_and_relearn_starts_over(registry):
    cfg = SegmentConfig(adapt_rate=0.2)                    # fast adaptation: a still object would be absorbed
    seg, bg, rng = _learnt(registry, config=cfg)
    body = player_mask()
    img = paint(bg, body, SHIRT)
    seg.freeze()
    assert seg.frozen
    for _ in range(40):
        seg.apply([noisy(img, rng)])
    assert iou(seg.apply([noisy(img, rng)])[0], body) > 0.8   # frozen: still foreground
    seg.freeze(False)
    seg.relearn()                                          # "step out of view": the scene as it is now is background
    for _ in range(30):
        seg.apply([noisy(img, rng)])
    assert np.count_nonzero(seg.apply([noisy(img, rng)])[0]) < 0.05 * body.sum()


def test_global_lighting_step_is_compensated(registry):
    seg, bg, rng = _learnt(registry)
    body = player_mask()
    img = paint(bg, body, SHIRT)
    seg.apply([noisy(img, rng)])
    ious = [iou(seg.apply([noisy(img, rng, gain=0.72)])[0], body) for _ in range(10)]
    assert min(ious[3:]) > 0.8


def test_absent_camera_gives_none_and_others_work(registry):
    seg, bg, rng = _learnt(registry, cams=2)
    body = player_mask()
    out = seg.apply([None, noisy(paint(bg, body, SHIRT), rng)])
    assert out[0] is None and iou(out[1], body) > 0.8


def test_half_resolution_model_matches_the_plain_path(registry):
    plain, bg, rng = _learnt(registry)
    fast, _, _ = _learnt(registry, config=SegmentConfig(model_scale=0.5))
    body = player_mask()
    img = noisy(paint(bg, body, SHIRT), rng)
    a, b = plain.apply([img])[0], fast.apply([img])[0]
    assert b.shape == a.shape
    assert iou(a, b) > 0.85 and iou(b, body) > 0.8


def test_large_images_are_worked_small_and_masks_returned_full_size(registry):
    cfg = SegmentConfig(max_work_pixels=160 * 120)
    assert work_size(320, 240, cfg) == (160, 120)
    assert work_size(160, 120, cfg) == (160, 120)
    seg, bg, rng = _learnt(registry, config=cfg)
    body = player_mask()
    mask = seg.apply([noisy(paint(bg, body, SHIRT), rng)])[0]
    assert mask.shape == body.shape and iou(mask, body) > 0.75


def test_gain_estimate_ignores_the_player():
    bg = background(3)
    img = (bg * 0.8).astype(np.uint8)
    body = player_mask()
    img[body] = 255
    g = estimate_gain(img, bg, body)
    np.testing.assert_allclose(g, 0.8, atol=0.02)


def test_bad_input_is_reported(registry):
    seg = Segmenter(one_camera_rig(2), SegmentConfig(), registry)
    with pytest.raises(BodypadInputError, match="number of images"):
        seg.apply([background(0)])
    with pytest.raises(BodypadInputError, match="uint8"):
        seg.apply([background(0).astype(np.float32), None])
    with pytest.raises(BodypadInputError, match="segment.method"):
        Segmenter(one_camera_rig(1), SegmentConfig(method="nope"), registry)


def test_a_plugin_can_bring_its_own_extractor():
    import bodypad

    class Threshold:
        def __init__(self, camera, config):
            pass

        def apply(self, image, *, learning_rate):
            return np.where(image[..., 1] > 150, np.uint8(255), np.uint8(0))

        def background(self):
            return None

        def reset(self):
            pass

    class Plugin:
        @bodypad.hookimpl
        def bodypad_register_foreground(self, register):
            register("green", Threshold)

    reg = make_plugin_manager([Plugin()])
    seg = Segmenter(one_camera_rig(1), SegmentConfig(method="green", blur_px=0, regions={"grow_px": 0}), reg)
    body = player_mask()
    img = paint(np.full((240, 320, 3), 90, np.uint8), body, SHIRT)
    assert iou(seg.apply([img])[0], body) > 0.9


def test_lighting_is_followed_when_the_player_spans_the_frame(registry):
    # A player whose bounding box covers the whole view (arms out, close to the camera): the gain is
    # measured off the player's mask, not off their box, so a brightening (which no shadow test
    # removes) is still followed. Measured off the box, no sample was left, the gain froze, and in a
    # long session flicker then grew the mask frame by frame (the soak's collapse after ~9000 frames).
    seg, bg, rng = _learnt(registry)
    body = np.zeros(bg.shape[:2], bool)
    body[112:128, 4:-4] = True      # arms across the whole width
    body[4:-4, 150:170] = True      # and a body from top to bottom
    img = paint(bg, body, SHIRT)
    for _ in range(3):
        seg.apply([noisy(img, rng)])
    ious = [iou(seg.apply([noisy(img, rng, gain=g)])[0], body) for g in (1.05, 1.1, 1.15, 1.15, 1.1, 1.05, 1.1)]
    assert min(ious) > 0.8, ious


def test_a_long_still_session_does_not_grow_a_margin_round_the_player(registry):
    # Teaching the tiles next to the player with the player replaced by the (noise-free) background
    # image shrank their variance until the camera's flicker next to the player was foreground: the
    # masks grew a margin (areas up to 1.45x the body with hidden_noise off). adapt_rate is raised so
    # that minutes pass in 600 frames; the flicker (±2.5 %) stays under the gain tolerance, as a real
    # camera's does.
    seg = Segmenter(one_camera_rig(1), SegmentConfig(adapt_rate=0.01), registry)
    rng = np.random.default_rng(0)
    bg = background(0)
    for _ in range(30):
        seg.apply([noisy(bg, rng, gain=rng.uniform(0.975, 1.025))])
    body = player_mask()
    img = paint(bg, body, SHIRT)
    areas = []
    for i in range(600):
        m = seg.apply([noisy(img, rng, gain=rng.uniform(0.975, 1.025))])[0]
        if i % 100 == 99:
            areas.append(int(m.sum()))
    assert iou(m, body) > 0.9
    assert max(areas) < 1.1 * body.sum(), (areas, int(body.sum()))


def test_hidden_pixels_are_taught_the_background_with_the_frames_flicker_and_noise():
    # What the model is taught where the player hides the background: the background scaled by the
    # frame's brightness ratio, with noise of the visible pixels' scale (not the bare, noise-free mean).
    from bodypad.pipeline.segment import _hide

    rng = np.random.default_rng(1)
    bg = background(0)
    frame = np.clip(np.rint(bg.astype(np.float32) * 1.02 + rng.normal(0, 3.0, bg.shape)), 0, 255).astype(np.uint8)
    hidden = np.zeros(bg.shape[:2], bool)
    hidden[60:180, 100:220] = True
    frame[hidden] = SHIRT
    bare = _hide(frame, bg, hidden, None)
    assert np.array_equal(bare[hidden], bg[hidden]) and np.array_equal(bare[~hidden], frame[~hidden])
    taught = _hide(frame, bg, hidden, np.random.default_rng(0))
    assert np.array_equal(taught[~hidden], frame[~hidden])
    d = taught[hidden].astype(np.float32) - bg[hidden].astype(np.float32) * 1.02
    assert np.all(np.abs(d.mean(axis=0)) < 0.5), d.mean(axis=0)
    assert np.all(np.abs(d.std(axis=0) - 3.0) < 0.6), d.std(axis=0)


@pytest.mark.parametrize("n", [1, 2, 3, 50, 51, 5497, 6348])
def test_fast_medians_equal_numpy(n):
    """The segmenter's medians (gain, hidden pixels' noise) are numpy's to the bit, odd and even lengths."""
    from bodypad.pipeline.segment import median_of

    rng = np.random.default_rng(n)
    x = (rng.integers(1, 256, (n, 3)) / rng.integers(12, 256, (n, 3))).astype(np.float32)
    x[: n // 3, 1] = x[0, 1]  # ties
    for j in range(3):
        assert median_of(np.ascontiguousarray(x[:, j])) == np.median(x[:, j])


def _plain_gain(img, bg, excl, step):
    i = img[::step, ::step].reshape(-1, 3)
    b = bg[::step, ::step].reshape(-1, 3)
    ok = (b.min(axis=1) >= 12) & (i.max(axis=1) < 250) & ~excl[::step, ::step].reshape(-1)
    return np.median(i[ok].astype(np.float32) / b[ok].astype(np.float32), axis=0)


@pytest.mark.parametrize("compiled", [False, True])
def test_gain_equals_the_plain_formula(compiled):
    """estimate_gain (per-channel planes, or one compiled pass) gives what the plain (N, 3) formula gives, on
    strided inputs too, for odd and even sample counts (the even median is the two middle values' mean)."""
    if compiled:
        pytest.importorskip("numba", reason="the compiled pass needs numba")
    rng = np.random.default_rng(3)
    bg = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
    img = np.clip(bg * np.array([0.8, 0.9, 1.1]) + rng.normal(0, 4, bg.shape), 0, 255).astype(np.uint8)
    parity = set()
    for x1 in (100, 101, 117):
        excl = np.zeros(bg.shape[:2], bool)
        excl[30:90, 50:x1] = True
        for step in (1, 3, 7):
            i, b = img[::step, ::step].reshape(-1, 3), bg[::step, ::step].reshape(-1, 3)
            parity.add(int(((b.min(axis=1) >= 12) & (i.max(axis=1) < 250) & ~excl[::step, ::step].reshape(-1)).sum()) % 2)
            assert np.array_equal(estimate_gain(img, bg, excl, step=step, compiled=compiled),
                                  _plain_gain(img, bg, excl, step))
            view = (img[::2, ::2], bg[::2, ::2], excl[::2, ::2])  # strided views, as the segmenter passes them
            assert np.array_equal(estimate_gain(*view, step=step, compiled=compiled), _plain_gain(*view, step))
    assert parity == {0, 1}
    np.testing.assert_allclose(estimate_gain(img, bg, None, compiled=compiled), [0.8, 0.9, 1.1], atol=0.02)
    assert estimate_gain(img[:5, :5], bg[:5, :5], None, compiled=compiled) is None   # fewer than 50 samples


def test_the_compiled_rank_selection_is_the_order_statistic():
    # the compiled gain's medians count ranks in two histograms; the k-th at a bin's very edge included
    nb = pytest.importorskip("bodypad.pipeline._segment_nb", reason="the compiled loops need numba")
    rng = np.random.default_rng(1)
    top = len(nb.RATIO_VALUE)
    coarse, fine = np.empty((top >> 8) + 1, np.int64), np.empty(256, np.int64)
    cases = [np.array([0] * 5 + [256] * 6, np.int32), np.array([255] * 4 + [256] * 4, np.int32),
             np.array([top - 1] * 3, np.int32), np.array([7], np.int32)]
    cases += [rng.integers(0, top, n).astype(np.int32) for n in (2, 9, 100, 6340)]
    cases += [rng.choice([511, 512, 513], n).astype(np.int32) for n in (10, 11)]
    for r in cases:
        for k in sorted({0, len(r) // 2, len(r) - 1} | {int(i) for i in np.flatnonzero(np.diff(np.sort(r)))}):
            assert nb._rank_select(r, len(r), k, coarse, fine) == np.partition(r, k)[k], (r, k)
    # the tables: a ratio's rank orders it among all uint8 ratios (equal floats, equal ranks)
    i, b = rng.integers(0, 256, 5000), rng.integers(1, 256, 5000)
    v = i.astype(np.float32) / b.astype(np.float32)
    rk = nb.RATIO_RANK[i * 256 + b]
    assert np.array_equal(nb.RATIO_VALUE[rk], v)


def test_the_compiled_median_is_numpys():
    # the selection behind the compiled gain and hidden pixels: ties, sorted and reversed runs, one value
    nb = pytest.importorskip("bodypad.pipeline._segment_nb", reason="the compiled loops need numba")
    rng = np.random.default_rng(0)
    cases = [np.ones(7, np.float32), np.arange(1000, dtype=np.float32), np.arange(1001, dtype=np.float32)[::-1].copy(),
             np.float32([3.0]), np.float32([2.0, 1.0])]
    for n in list(range(1, 60)) + [999, 5000, 5001]:
        cases.append((rng.integers(0, 4, n) / rng.integers(1, 4, n)).astype(np.float32))   # few distinct values
        cases.append(rng.normal(0, 1, n).astype(np.float32))
    for x in cases:
        want = np.float32(np.median(x))
        got = nb._median_inplace(x.copy())
        assert got == want and np.float32(got).tobytes() == want.tobytes(), (len(x), got, want)
