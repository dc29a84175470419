"""The renderer's honest minimums, measured on rendered frames: noise, shadow, flicker, contrast; and scenarios."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.skeleton import JOINT_INDEX
from bodypad.synthetic import Phase, World


def _grey(im: np.ndarray) -> np.ndarray:
    return im.astype(np.float64).mean(axis=2)


def test_sensor_noise_sigma_at_least_3(small) -> None:
    w = World("man", motion="commands", size=small, seconds=2.0, scenario=("empty_start:2",))
    a, b = w.frame(10), w.frame(11)   # empty scene, consecutive frames: the light hardly changes
    for x, y in zip(a, b):
        x, y = x.astype(np.float64), y.astype(np.float64)
        ok = (x > 25) & (x < 230) & (y > 25) & (y < 230)
        d = (x - y)[ok]
        sigma = d.std() / np.sqrt(2)
        assert sigma >= 3.0, f"per-pixel noise σ = {sigma:.2f} grey levels"
        assert abs(d.mean()) < 1.0


def test_illumination_flicker_at_least_5_percent(small) -> None:
    w = World("man", motion="commands", size=small, seconds=5.0, scenario=("empty_start:5",))
    means = np.array([[_grey(im).mean() for im in w.frame(i)] for i in range(0, 125, 2)])
    for c in range(means.shape[1]):
        m = means[:, c]
        half_range = (m.max() - m.min()) / (m.max() + m.min())
        assert half_range >= 0.05, f"flicker ±{100 * half_range:.1f} %"
        assert half_range < 0.09
        assert np.abs(np.diff(m)).max() / m.mean() < 0.02, "flicker is slow"


def test_floor_shadow_darkens_at_least_30_percent_near_the_feet(small) -> None:
    w = World("man", motion=[Phase("arms_down", 3.0)], size=small, seconds=3.0, scenario=("empty_start:1",))
    i_empty, i_player = 20, 45
    empty, player = w.frame(i_empty), w.frame(i_player)
    truth = w.truth(i_player)
    feet = truth.joints[[JOINT_INDEX["left_foot"], JOINT_INDEX["right_foot"]], :2]
    measured = []
    for c, cam in enumerate(w.cameras):
        fxy = w.renderer.backgrounds[c].floor_xy
        dist = np.min(np.linalg.norm(fxy[:, :, None, :] - feet[None, None], axis=-1), axis=2)
        near = (dist < 0.15) & ~truth.player_masks[c]
        far = np.isfinite(dist) & (dist > 1.5)
        if near.sum() < 20:
            continue
        g_e, g_p = _grey(empty[c]), _grey(player[c])
        light = g_p[far].mean() / g_e[far].mean()   # the flicker between the two frames
        dark = 1.0 - (g_p[near].mean() / g_e[near].mean()) / light
        measured.append(dark)
        # the truth's shadow mask marks the darkened floor
        assert (truth.shadow_masks[c] & near).sum() > 0.5 * near.sum()
        assert not (truth.shadow_masks[c] & truth.player_masks[c]).any()
    assert len(measured) >= 3
    assert min(measured) >= 0.30, f"darkening near the feet: {np.round(measured, 3)}"


def test_background_has_real_contrast(small) -> None:
    w = World("man", motion="commands", size=small, seconds=1.0)
    for im in w.frame(0):
        g = _grey(im)
        lo, hi = np.percentile(g, [5, 95])
        assert g.std() > 25 and hi - lo > 80


def test_lighting_step_and_camera_dark(small) -> None:
    w = World("man", motion="commands", size=small, seconds=10.0,
              scenario=("empty_start", "lighting_step:4", "camera_dark:2"))
    before = [_grey(im).mean() for im in w.frame(99)]
    after = [_grey(im).mean() for im in w.frame(100)]
    events = dict(enumerate(w.truth_events()))
    assert "lighting_step" in events[100]
    ratio = np.array(after) / np.array(before)
    assert np.all((ratio > 0.62) & (ratio < 0.82)), ratio
    dark = w.truth_camera_dark()
    i_dark = int(np.argmax(dark[:, 2]))
    assert dark[:, [0, 1, 3]].sum() == 0 and dark[:, 2].sum() == 3 * w.fps
    assert w.truth(i_dark + 5).camera_dark == (False, False, True, False)
    seen = [_grey(im).mean() for im in w.frame(i_dark + 5)]
    assert seen[2] < 0.1 * np.mean(seen[:2])
    assert not dark[-1, 2], "and back"
    assert any("camera_dark:cam_03" in e for e in events.values())
    assert any("camera_restored:cam_03" in e for e in events.values())


def test_bystander_walks_through_the_edge_and_is_not_the_player(small) -> None:
    kw = dict(motion="commands", size=small, seconds=9.0)
    w = World("woman", scenario=("empty_start", "bystander:3"), **kw)
    ref = World("woman", scenario=("empty_start",), **kw)
    seen = 0
    for i in range(80, 180, 10):
        tb, tr = w.truth(i), ref.truth(i)
        assert tb.in_volume == tr.in_volume
        fb, fr = w.frame(i), ref.frame(i)
        for c in range(4):
            assert not (tb.player_masks[c] & ~tr.player_masks[c]).any(), "the bystander is not in the player mask"
            diff = np.abs(fb[c].astype(int) - fr[c].astype(int)).max(axis=2) > 40
            seen += int((diff & ~tr.player_masks[c]).sum() > 200)
    assert seen >= 3, "the bystander is visible in some views"
    ev = [e for es in w.truth_events() for e in es]
    assert "bystander_entered" in ev and "bystander_left" in ev


def test_player_leaves_and_comes_back(small) -> None:
    w = World("man", motion="commands", size=small, scenario=("empty_start", "leave_return"))
    present, inside = w.truth_present(), w.truth_in_volume()
    gone = np.flatnonzero(~present[60:]) + 60
    assert len(gone) >= 2.5 * w.fps, "gone for a while"
    assert np.all(np.diff(gone) == 1), "once"
    back = gone[-1] + 1
    assert present[back:].all() and inside[back + int(3 * w.fps):].any(), "and back"
    assert not inside[gone[0] - 5:gone[0]].any(), "it walked out of the play volume first"
    ev = [e for es in w.truth_events() for e in es]
    assert ev.index("player_left_volume") < ev.index("player_disappeared") < ev.index("player_appeared", 1)
    assert ev.count("player_entered_volume") == 2
    t = w.truth(int(gone[0]) + 10)
    assert not any(m.any() for m in t.player_masks) and t.pose is None and not t.player_present
    assert np.isnan(w.truth_joints()[gone]).all()


@pytest.mark.parametrize("subject", ["woman", "man", "broad_man"])
def test_clothes_or_skin_come_close_to_the_background_in_some_views(subject: str, small) -> None:
    w = World(subject, motion="session", size=small, seconds=30.0)
    best = 0.0
    for i in range(60, 700, 80):
        ims, t = w.render(i)
        for c in range(4):
            m = t.player_masks[c]
            if m.sum() < 50:
                continue
            behind = w.renderer.bg_u8[c].astype(float) * w._scn.gains(i)[c]
            close = np.linalg.norm(ims[c].astype(float) - behind, axis=2)[m] < 30
            best = max(best, close.mean())
    assert best > 0.03, f"at most {100 * best:.1f} % of the player's pixels look like the background behind them"
