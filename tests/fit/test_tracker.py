"""The tracker on capsule bodies voxelised directly (no cameras): behaviour that matters."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.models.config.fit import FitConfig
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.fit import PART_NAMES, Tracker
from bodypad.pipeline.types import Hull

from .body import GRID, occupancy, skeleton

DT = 1 / 25


def _arms(a: float, up: float = 0.0) -> dict:
    """Arms from hanging (a=0) to horizontal (a=1), then raised by ``up`` (0..1) above the shoulders."""
    z = -3 * (1 - a) + 2.0 * up + 1e-3
    return dict(left_arm=((-1, 0, z), (-1, 0, z)), right_arm=((1, 0, z), (1, 0, z)))


def _run(frames: list[np.ndarray], tracker: Tracker | None = None) -> tuple[Tracker, list]:
    tr = tracker or Tracker(FitConfig(), GRID)
    out = []
    for i, j in enumerate(frames):
        out.append((tr.update(occupancy(j), i * DT), j))
    return tr, out


def _errors(results: list) -> np.ndarray:
    return np.array([np.linalg.norm(r.joints - j, axis=1) for r, j in results if r.tracked])


def test_tpose_to_arms_down_is_tracked_with_the_players_own_sides() -> None:
    frames = [skeleton(**_arms(1.0))] * 5 + [skeleton(**_arms(1 - i / 20)) for i in range(21)]
    _, res = _run(frames)
    assert all(r.state == "tracked" for r, _ in res)
    e = _errors(res)
    assert e.mean() < 0.05, e.mean(0)
    # the player faces +y, so their left is −x
    last = res[-1][0].joints
    assert last[J["left_shoulder"], 0] < last[J["right_shoulder"], 0]
    assert last[J["left_hand"], 0] < last[J["right_hand"], 0]


@pytest.mark.parametrize("yaw", [90.0, -135.0])
def test_sides_follow_the_facing_direction(yaw: float) -> None:
    frames = [skeleton(yaw_deg=yaw, **_arms(1.0))] * 4
    _, res = _run(frames)
    r, j = res[-1]
    assert r.tracked
    for side in ("left", "right"):
        for part in ("shoulder", "hand", "hip"):
            k = J[f"{side}_{part}"]
            assert np.linalg.norm(r.joints[k] - j[k]) < 0.08, (side, part)


def test_arms_raised_above_the_head_are_followed() -> None:
    frames = [skeleton(**_arms(1.0))] * 3 + [skeleton(**_arms(1.0, up=i / 15)) for i in range(16)]
    _, res = _run(frames)
    r, j = res[-1]
    assert r.tracked
    for k in ("left_hand", "right_hand", "head"):
        assert np.linalg.norm(r.joints[J[k]] - j[J[k]]) < 0.08, k


def test_empty_hull_is_empty_and_the_track_comes_back() -> None:
    tr, res = _run([skeleton(**_arms(1.0))] * 3)
    empty = Hull(indices=np.zeros((0, 3), np.int32), centres=np.zeros((0, 3)), views=np.zeros(0, np.uint8),
                 n_views=4, voxel_m=0.02)
    r = tr.update(empty, 0.2)
    assert r.state == "empty" and not r.tracked and np.all(np.isnan(r.joints)) and len(r.labels) == 0
    # back, in another upright stance and somewhere else: tracked again at once, every point close
    j = skeleton(x=0.3, y=-0.2, **_arms(0.0))
    r = tr.update(occupancy(j), 0.24)
    r = tr.update(occupancy(j), 0.28)
    assert r.state == "tracked"
    assert np.linalg.norm(r.joints - j, axis=1).max() < 0.08


def test_a_stance_that_is_not_upright_does_not_initialise() -> None:
    tr = Tracker(FitConfig(), GRID)
    crouched = skeleton(**_arms(1.0))
    crouched[:, 2] *= 0.5  # half height: no plausible stature
    r = tr.update(occupancy(crouched), 0.0)
    assert r.state == "lost" and not r.tracked and np.all(np.isnan(r.joints))


def test_labels_name_the_parts_around_the_fitted_points() -> None:
    j = skeleton(**_arms(1.0))
    hull = occupancy(j)
    tr = Tracker(FitConfig(), GRID)
    r = tr.update(hull, 0.0)
    assert r.labels.shape == (len(hull),) and r.labels.dtype == np.int8
    assert r.labels.min() >= -1 and r.labels.max() < len(PART_NAMES)
    near_head = np.linalg.norm(hull.centres - j[J["head"]], axis=1) < 0.06
    assert np.mean(r.labels[near_head] == PART_NAMES.index("head")) > 0.9
    near_lhand = np.linalg.norm(hull.centres - j[J["left_hand"]], axis=1) < 0.03
    assert np.mean(r.labels[near_lhand] == PART_NAMES.index("left_lower_arm")) > 0.5


def test_reset_forgets_the_player() -> None:
    tr, _ = _run([skeleton(**_arms(1.0))] * 2)
    assert tr.model is not None
    tr.reset()
    assert tr.model is None
    small = skeleton(H=1.5, **_arms(1.0))
    tr.update(occupancy(small, H=1.5), 0.0)
    assert tr.model is not None and abs(tr.model.stature - 1.5) < 0.06


def test_confidence_is_a_fraction_per_point() -> None:
    _, res = _run([skeleton(**_arms(1.0))] * 3)
    c = res[-1][0].confidence
    assert c.shape == (15,) and np.all((c >= 0) & (c <= 1)) and c[J["head"]] > 0.5


@pytest.mark.parametrize("release", [0.25, 0.0])
def test_a_misplaced_hand_returns_to_its_forearm(release: float) -> None:
    # The jump limit held a hand that had once gone wrong in place for good: the limb fit found the
    # forearm again every frame, and every frame the return was "an impossible jump". A jump away from
    # a position no voxel supports is taken (full pipeline: the man's left hand stayed 0.4 m off, in
    # empty space, through every Y-pose of the scripted session).
    frames = [skeleton(**_arms(1.0))] * 4
    # (jump_hold_s=0: no time limit on the hold, so only the empty-space release can bring it back)
    tr, res = _run(frames, Tracker(FitConfig(jump_release_support=release, jump_hold_s=0.0), GRID))
    st = tr._state
    elbow = st.joints[J["left_elbow"]]
    wrong = elbow + np.array([0.0, -0.2, -0.2])      # forearm folded down and back, into empty space
    st.joints[J["left_hand"]] = wrong
    st.dirs["left_arm"] = (st.dirs["left_arm"][0], (wrong - elbow) / np.linalg.norm(wrong - elbow))
    for i in range(4, 10):                          # time goes on from the first run
        r = tr.update(occupancy(frames[0]), i * DT)
    err = np.linalg.norm(r.joints[J["left_hand"]] - frames[0][J["left_hand"]])
    if release > 0:
        assert err < 0.08, err
    else:
        assert err > 0.15, err   # the old rule keeps it off: the test can tell the two apart


@pytest.mark.parametrize("hold", [3, 0])  # frames (jump_hold_s = hold × DT)
def test_a_limb_held_back_where_other_voxels_are_comes_back_after_jump_hold_s(hold: int) -> None:
    # A forearm folded up onto the upper arm, then flung straight out in one frame: the return is "an
    # impossible jump", and the held (folded) forearm lies along voxels (the upper arm's), so the
    # empty-space release never fires: without a limit it stays folded for good (BVH arms_bend: the
    # man's right foot folded up at the hip for 7 s while the leg stood straight).
    t_arms = dict(left_arm=((-1, 0, 1e-3), (-1, 0, 1e-3)), right_arm=((1, 0, 1e-3), (1, 0, 1e-3)))

    def folded(k: float) -> dict:  # the left elbow bent upwards by 170·k degrees
        a = np.radians(170.0 * k)
        return dict(left_arm=((-1, 0, 1e-3), (-np.cos(a), 0.0, np.sin(a))), right_arm=t_arms["right_arm"])

    frames = ([skeleton(**t_arms)] * 6 + [skeleton(**folded(i / 8)) for i in range(9)] + [skeleton(**folded(1.0))] * 3
              + [skeleton(**t_arms)] * 8)
    _, res = _run(frames, Tracker(FitConfig(jump_hold_s=hold * DT), GRID))
    err = [float(np.linalg.norm(r.joints[J["left_hand"]] - j[J["left_hand"]])) for r, j in res]
    back = err[-8 + hold + 1:]                      # the frames after the hold has run out
    if hold:
        assert max(back) < 0.05, err
    else:
        assert min(back) > 0.3, err  # held folded at the shoulder for good: the test tells the two apart


def test_a_finer_grid_is_fitted_at_the_20mm_density_and_every_voxel_is_labelled() -> None:
    from bodypad.models.grid import VoxelGridSpec

    fine = VoxelGridSpec(lo=GRID.lo, hi=GRID.hi, voxel_m=0.01)
    tr = Tracker(FitConfig(), fine)
    keep = tr._subset(80_000)
    assert keep is not None and len(keep) == 10_000  # (10 / 20)³ of the voxels
    assert np.all(np.diff(keep) > 0) and keep[-1] < 80_000  # sorted, distinct, in range
    assert Tracker(FitConfig(), GRID)._subset(30_000) is None  # at 20 mm: every voxel (up to max_points)
    assert Tracker(FitConfig(fit_voxel_m=0.0), fine)._subset(30_000) is None  # 0: every voxel
    assert len(Tracker(FitConfig(), GRID)._subset(50_000)) == 40_000  # max_points still caps
    # a skipped voxel takes the label of the kept one before it (the first kept one's before it)
    from bodypad.pipeline.fit.tracker import _spread_labels

    rng = np.random.default_rng(4)
    for m, n in ((80_000, 10_000), (50, 1), (50, 50), (7, 3)):
        keep = np.sort(rng.choice(m, n, replace=False))
        sub = rng.integers(-1, 10, n).astype(np.int8)
        assert np.array_equal(_spread_labels(sub, keep, m),
                              sub[np.maximum(np.searchsorted(keep, np.arange(m), side="right") - 1, 0)])
    # a hull carved at 10 mm: fitted on the subsample, labels for every voxel, the same skeleton
    frames = [skeleton(**_arms(1.0))] * 5 + [skeleton(**_arms(1 - i / 10)) for i in range(11)]
    for i, j in enumerate(frames):
        hull = occupancy(j, grid=fine)
        res = tr.update(hull, i * DT)
    assert res.tracked and len(res.labels) == len(hull) and (res.labels >= 0).mean() > 0.9
    assert np.linalg.norm(res.joints - frames[-1], axis=1).mean() < 0.05


def test_shoulders_stay_with_a_neck_that_is_held_back() -> None:
    # The shoulders are placed from the neck before the jump limit may hold the neck back; left where they
    # were, they drifted by the neck estimate's error every frame it stayed held (22 m in 3 s of the broad
    # man's BVH arms_bend).
    tr, res = _run([skeleton(**_arms(1.0))] * 4)
    prev = tr._state.joints.copy()
    joints = prev.copy()
    joints[[J["neck"], J["left_shoulder"], J["right_shoulder"]]] += np.array([0.0, 0.0, -0.5])  # a neck 0.5 m off
    tr._constrain(joints, np.ones(15), prev, np.zeros(3), DT)
    assert np.allclose(joints[J["neck"]], prev[J["neck"]])
    for s in ("left_shoulder", "right_shoulder"):
        assert np.allclose(joints[J[s]], prev[J[s]]), s


def test_a_fit_with_its_pelvis_below_the_floor_fails_validation() -> None:
    frames = [skeleton(**_arms(1.0))] * 8
    tr, res = _run(frames[:4])
    assert res[-1][0].tracked
    tr._state.floor_z = 2.0  # as if the fitted pelvis had gone under the floor
    states = [tr.update(occupancy(j), (4 + i) * DT).tracked for i, j in enumerate(frames[4:])]
    assert not all(states), states


def test_the_outer_edge_leaves_arms_held_out_sideways_and_brings_hanging_ones_out() -> None:
    # an arm along the lateral axis has no outer side to move along: its joints are those of the sphere steps
    tpose = [skeleton(**_arms(1.0))] * 6
    _, on = _run(tpose)
    _, off = _run(tpose, Tracker(FitConfig(limb_outer_edge=False), GRID))
    arms = [J[n] for n in ("left_elbow", "left_hand", "right_elbow", "right_hand")]
    for (a, _), (b, _) in zip(on, off):
        assert np.allclose(a.joints[arms], b.joints[arms], atol=1e-3)
    # the capsule body has no phantom volume (its voxels are the body's own): hanging arms' hands stay within a
    # centimetre (the estimator's own bias, about 4 mm here; the hull's phantom pulls them 1-4 cm in without it)
    down = [skeleton(**_arms(0.05))] * 6
    _, on = _run(down)
    hands = [J["left_hand"], J["right_hand"]]
    assert max(np.linalg.norm(r.joints[hands] - j[hands], axis=1).max() for r, j in on[1:]) < 0.01


def test_loose_sleeves_are_measured_so_that_hanging_arms_stay_on_the_body() -> None:
    # clothes 3 cm thick over the capsules: arms held clear of the body (45° out) teach the fitter how wide
    # the limbs are; hanging again, the outer edge then puts the hands on the arms' axes, not 3 cm out
    out = [skeleton(**_arms(0.5))] * 24
    down = [skeleton(**_arms(0.5 - 0.45 * k / 8)) for k in range(1, 9)] + [skeleton(**_arms(0.05))] * 6
    hands = [J["left_hand"], J["right_hand"]]
    err = {}
    for learn in (True, False, "default"):
        # the radii alone (end_recentre, which also moves the hands onto their forearms, off), then the defaults
        cfg = FitConfig() if learn == "default" else FitConfig(limb_girth_from_data=learn, end_recentre=())
        tr = Tracker(cfg, GRID)
        res = [tr.update(occupancy(j, inflate=0.03), i * DT) for i, j in enumerate(out + down)]
        assert all(r.tracked for r in res)
        # sideways (the body's lateral axis is x here); the hands' vertical offset is the capsules' end, either way
        err[learn] = max(float(np.abs(r.joints[hands, 0] - j[hands, 0]).max()) for r, j in zip(res[-4:], down[-4:]))
        if learn is True:
            prior = tr.model.girth["elbow"]
            assert prior.learnt and prior.value > 0.023 * tr.model.stature + 0.02  # wider than the table by the clothes
    assert err[True] < 0.01 and err[False] > 0.02 and err["default"] < 0.01


def test_one_knee_fitted_backwards_cannot_turn_the_body_round_but_a_back_bend_and_knee_do() -> None:
    """The front/back votes: a knee held off its hip-foot line votes for the side it bends to (knees bend
    forward). A knee *fitted* behind the leg (a leg lost in the phantom between the legs) votes backwards on
    every frame; with the default weights that vote alone must never swap left and right (it did on the
    man's session at 35.5 s, and the body stayed mirrored for 4.5 s). Two cues together still do."""
    tr, res = _run([skeleton(**_arms(1.0))] * 3)
    assert res[-1][0].tracked
    st = tr._state
    joints = np.array(res[-1][0].joints, dtype=float)
    lat = joints[J["left_hip"]] - joints[J["right_hip"]]
    lat = lat / np.linalg.norm(lat)
    fwd = np.cross(lat, [0.0, 0.0, 1.0])
    bad = joints.copy()
    bad[J["right_knee"]] -= 0.15 * fwd  # the right knee fitted 15 cm behind its leg
    assert not any(tr._facing_vote(bad.copy(), lat, st) for _ in range(300))
    cfg = tr.config
    assert st.facing < -0.95 * cfg.facing_knee_vote / (1 - cfg.facing_decay)  # it did vote backwards, all along
    bent = bad.copy()
    bent[J["neck"]] -= 0.3 * fwd  # and the spine leant backwards: two cues
    assert any(tr._facing_vote(bent.copy(), lat, st) for _ in range(60))


@pytest.mark.parametrize("rate_deg_s", [100.0, -300.0])
def test_a_fast_turn_keeps_the_players_sides(rate_deg_s: float) -> None:
    # the BVH walk's performer turns ~95 degrees in a second; the smoothed lateral lagged more than 90 degrees
    # behind and the sign continuity then kept it the wrong way round for 14 s. With the lateral predicted on at
    # its own yaw rate (fit.orientation_predict, off by default: docs/fitting.md) the hands stay on their sides.
    arms = dict(left_arm=((-1, 0, -1.2), (-1, 0.3, -1.2)), right_arm=((1, 0, -1.2), (1, 0.3, -1.2)))
    still = [skeleton(**arms)] * 10
    turn = [skeleton(yaw_deg=rate_deg_s * DT * i, **arms) for i in range(1, int(200 / abs(rate_deg_s) / DT))]
    frames = still + turn + [turn[-1]] * 10
    for predict in (False, True):
        _, res = _run(frames, Tracker(FitConfig(orientation_predict=predict), GRID))
        assert all(r.state == "tracked" for r, _ in res)
        e = _errors(res)
        hands = e[:, [J["left_hand"], J["right_hand"]]]
        assert hands.max() < 0.15, (predict, hands.max(axis=0))  # a swapped hand is ~0.6 m off
    # the prediction's rate is the turn's own (measured over the turn), and nothing without the option
    tr, _ = _run(still + turn, Tracker(FitConfig(orientation_predict=True), GRID))
    assert tr._state.yaw_rate == pytest.approx(np.radians(rate_deg_s), rel=0.2)
    tr, _ = _run(still + turn, Tracker(FitConfig(orientation_predict=False), GRID))
    assert tr._state.yaw_rate == 0.0


def test_a_track_started_the_wrong_way_round_is_turned_by_the_feet_within_its_first_second(monkeypatch) -> None:
    # The initialiser reads front from back from one frame's feet; the Pose2Sim demo's first frame (one leg
    # reaching back) read backwards and the track stayed turned round for 25 frames, until the knees' and the
    # spine's votes turned it. Over the track's first second the feet vote every upright frame
    # (fit.facing_feet_s): a track started backwards (the first cue forced wrong here) is turned within it.
    # A body standing still, arms down, knees straight, casts no other vote: without the feet it stays so.
    import bodypad.pipeline.fit.tracker as trm

    real = trm.facing_from_feet
    calls = []

    def wrong_first(*a, **k):
        calls.append(1)
        v = real(*a, **k)
        return -v if len(calls) == 1 else v

    monkeypatch.setattr(trm, "facing_from_feet", wrong_first)
    j = skeleton(left_arm=((-1, 0, -1), (-1, 0, -1)))  # the left arm a little out: its side is unambiguous
    for feet_s in (0.0, 1.0):
        calls.clear()
        _, res = _run([j] * 40, Tracker(FitConfig(facing_feet_s=feet_s), GRID))
        hand = _errors(res)[:, J["left_hand"]]
        assert hand[0] > 0.5  # started the wrong way round: the left hand fitted on the right
        if feet_s:
            assert hand[int(feet_s / DT):].max() < 0.05, hand
        else:
            assert hand.min() > 0.5, hand


def _broad_trunk(j: np.ndarray, extra: float = 0.06) -> Hull:
    """The capsule body with its trunk 2 × ``extra`` wider (an elliptic section of half axes 0.095 H + extra,
    0.065 H, pelvis to 0.1 m below the neck): a flank the torso's label (``torso_label_width`` of the measured
    width, the prior's here) leaves to the arms, as on a broad or leaning trunk."""
    h = occupancy(j)
    lo, vm, H = np.asarray(GRID.lo), GRID.voxel_m, 1.75
    n, pe = j[J["neck"]], j[J["pelvis"]]
    rng = [np.arange(int((a - l) / vm), int((b - l) / vm)) for a, b, l in
           ((pe[0] - 0.4, pe[0] + 0.4, lo[0]), (pe[1] - 0.2, pe[1] + 0.2, lo[1]), (pe[2], n[2] - 0.1, lo[2]))]
    idx = np.stack(np.meshgrid(*rng, indexing="ij"), -1).reshape(-1, 3)
    p = lo + (idx + 0.5) * vm - pe
    keep = (p[:, 0] / (0.095 * H + extra)) ** 2 + (p[:, 1] / (0.065 * H)) ** 2 <= 1
    ijk = np.unique(np.concatenate([h.indices, idx[keep]]), axis=0).astype(np.int32)
    return Hull(indices=ijk, centres=lo + (ijk + 0.5) * vm, views=np.full(len(ijk), 4, np.uint8), n_views=4,
                voxel_m=vm)


def test_an_arm_held_out_from_a_broad_trunk_is_not_fitted_down_its_flank() -> None:
    # The Pose2Sim demo's reference hulls: a leaning trunk wider than the torso's label, and the right arm held
    # out sideways; the tracked spheres, started down the side (the upright initialisation) or once drawn there,
    # followed the flank's voxels and held the elbow 0.25 m below the arm for 50 frames, its hand still right.
    # The flank retry (fit.arm_flank_retry) fits such an arm again on the voxels off the body, and the jump hold
    # does not hold its return back.
    j = skeleton(left_arm=((-1, 0, 0.3), (-1, 0, 0.3)))  # the left arm out and a little up, the right one down
    for retry in (0.0, 0.5):
        tr = Tracker(FitConfig(arm_flank_retry=retry), GRID)
        res = [tr.update(_broad_trunk(j), i * DT) for i in range(4)]
        elbow = [float(np.linalg.norm(r.joints[J["left_elbow"]] - j[J["left_elbow"]])) for r in res]
        st = tr._state  # then the arm put down the flank, as the tracked state
        sh, el0, ha0 = (st.joints[J[n]] for n in ("left_shoulder", "left_elbow", "left_hand"))
        L1, L2 = np.linalg.norm(el0 - sh), np.linalg.norm(ha0 - el0)
        el = sh + np.array([0.0, 0.0, -L1])
        ha = el + st.lateral * L2
        st.joints[J["left_elbow"]], st.joints[J["left_hand"]] = el, ha
        st.dirs["left_arm"] = ((el - sh) / L1, (ha - el) / L2)
        after = [float(np.linalg.norm(tr.update(_broad_trunk(j), i * DT).joints[J["left_elbow"]] - j[J["left_elbow"]]))
                 for i in range(4, 10)]
        right = [float(np.linalg.norm(r.joints[J["right_hand"]] - j[J["right_hand"]])) for r in res]
        if retry:
            assert max(elbow[1:]) < 0.05 and max(after) < 0.05, (elbow, after)
            assert max(right) < 0.08, right  # the hanging arm beside the same flank stays where it is
        else:
            assert min(elbow[1:]) > 0.3 and min(after) > 0.3, (elbow, after)  # down the flank, for good
