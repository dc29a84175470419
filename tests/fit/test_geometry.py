"""The fitter's vector helpers on hand-made point sets."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.pipeline.fit.geometry import (Nearby, axis_coords, centroid, cross3, dot_rows, in_cylinder, in_sphere, kmeans2, line_fit_2d,
                                            in_cube, median, offsets, percentile, row_sum, sq_dist, sq_norms, take_rows, unit,
                                            xy_dist)
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.fit.limbs import segment_dist2, two_bone, validate_roots


def test_sphere_and_cylinder_masks_select_the_right_points() -> None:
    pts = np.array([[0, 0, 0], [0.09, 0, 0], [0.11, 0, 0], [0, 0, 0.5], [0.05, 0, 1.1]], float)
    assert in_sphere(pts, np.zeros(3), 0.1).tolist() == [True, True, False, False, False]
    cyl = in_cylinder(pts, np.zeros(3), np.array([0, 0, 1.0]), 0.1)
    assert cyl.tolist() == [True, True, False, True, False]


def _line_fit_2d_plain(xy: np.ndarray) -> tuple[np.ndarray, float, float]:
    c = xy - xy.mean(axis=0)
    w, v = np.linalg.eigh(c.T @ c / len(xy))
    return v[:, 1], float(np.sqrt(max(w[1], 0.0))), float(np.sqrt(max(w[0], 0.0)))


def test_column_kernels_equal_the_plain_row_expressions_bit_for_bit() -> None:
    # the helpers work a column at a time for speed; the fit's results must not move by a single bit
    rng = np.random.default_rng(7)
    for n in (0, 1, 2, 3, 5, 17, 1000, 20011):
        scale = rng.choice([0.01, 1.0, 3.0])
        pts = rng.normal(size=(n, 3)) * scale + rng.normal(size=3)
        c, b = rng.normal(size=3) * scale, rng.normal(size=3)
        axis = b / np.linalg.norm(b)
        d = pts - c
        dd = np.einsum("ij,ij->i", d, d)
        assert np.array_equal(offsets(pts, c), d) and offsets(pts, c).flags.c_contiguous
        assert np.array_equal(sq_norms(d), dd) and np.array_equal(sq_dist(pts, c), dd)
        r = float(np.median(np.sqrt(dd))) if n else 1.0
        assert np.array_equal(in_sphere(pts, c, r), dd <= r * r)
        assert np.array_equal(xy_dist(pts, c), np.linalg.norm(pts[:, :2] - c[:2], axis=1))
        assert np.array_equal(in_cube(pts, c, r), np.all(np.abs(pts - c) <= r, axis=1))
        # a row's dot product is (x·v₀ + y·v₁) + z·v₂, not BLAS's d @ v (whose order and fused multiply-adds
        # the compiled kernels could not reproduce: tests/fit/test_compiled.py)
        dot = (d[:, 0] * axis[0] + d[:, 1] * axis[1]) + d[:, 2] * axis[2]
        assert np.array_equal(dot_rows(d, axis), dot) and np.allclose(dot, d @ axis)
        s, r2 = axis_coords(pts, c, axis)
        assert np.array_equal(s, dot) and np.array_equal(r2, dd - dot ** 2)
        ab = b - c
        dab = (d[:, 0] * ab[0] + d[:, 1] * ab[1]) + d[:, 2] * ab[2]
        t = np.clip(dab / float(ab @ ab), 0.0, 1.0)
        assert np.array_equal(segment_dist2(pts, c, b), dd - 2 * t * dab + t * t * float(ab @ ab))
        assert np.array_equal(segment_dist2(pts, c, c), dd)
        mask = dd <= r * r
        assert np.array_equal(take_rows(pts, mask), pts[mask])
        # a row's dot product does not depend on the other rows (the head column's query on a Nearby subset
        # relies on it)
        assert np.array_equal(dot_rows(d, axis)[mask], dot_rows(offsets(pts[mask], c), axis))
        if mask.any():
            assert np.array_equal(centroid(pts, mask)[0], pts[mask].mean(axis=0))
            assert np.array_equal(row_sum(pts[mask][:, :2].copy()), np.add.reduce(pts[mask][:, :2], axis=0))
        if n > 1:  # odd and even counts
            assert median(dd) == np.median(dd) and median(dd[1:]) == np.median(dd[1:])
        xy = np.stack([d @ axis, dd], axis=1)
        assert all(np.array_equal(a, b) for a, b in zip(line_fit_2d(xy), _line_fit_2d_plain(xy))) if n > 1 else True
        assert np.array_equal(cross3(c, b), np.cross(c, b)) and np.array_equal(cross3(b, [0.0, 0.0, 1.0]), np.cross(b, [0, 0, 1.0]))
        assert np.array_equal(unit(b), b / np.linalg.norm(b)) and np.array_equal(unit(np.zeros(3), fallback=c), c)


def test_percentile_equals_numpys_linear_percentile_bit_for_bit() -> None:
    # the outer-edge shift, the joint radii, the head's top and the torso's runs take percentiles of a few hundred
    # values every frame; the fast path must give np.percentile's value to the last bit, rounding included
    rng = np.random.default_rng(11)
    qs = (0.0, 2.0, 5.0, 50.0, 95.0, 98.0, 100.0, 100.0 / 3.0)
    for n in (1, 2, 3, 4, 7, 20, 101, 400, 2001):
        for scale in (1e-3, 0.3, 50.0):
            x = rng.normal(size=n) * scale + rng.normal()
            for v in (x, np.round(x, 1)):  # ties too
                for q in qs + (float(rng.uniform(0, 100)),):
                    got, want = percentile(v, q), float(np.percentile(v, q))
                    assert got == want, (n, q, got, want)
                    assert isinstance(got, float)
    assert np.isnan(percentile(np.array([1.0, np.nan, 3.0]), 50.0))  # what numpy says, not a wrong number
    x = rng.normal(size=50)
    before = x.copy()
    percentile(x, 95.0)
    assert np.array_equal(x, before)  # the caller's array is not reordered


def test_a_query_that_nearby_holds_selects_the_same_points_as_on_all() -> None:
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1, 1, (5000, 3))
    near = Nearby(pts, np.zeros(3), 0.5)
    assert np.array_equal(near.idx, np.flatnonzero(np.linalg.norm(pts, axis=1) <= 0.5))
    held = 0
    for _ in range(200):
        c, r = rng.uniform(-0.4, 0.4, 3), rng.uniform(0.01, 0.4)
        if not near.holds(c, r):
            assert np.linalg.norm(c) + r > 0.5 - 1e-6
            continue
        held += 1
        full = in_sphere(pts, c, r)
        assert np.array_equal(near.idx[in_sphere(near.pts, c, r)], np.flatnonzero(full))
        if full.any():
            assert np.array_equal(centroid(near.pts, in_sphere(near.pts, c, r))[0], centroid(pts, full)[0])
    assert held > 20
    # a sphere reaching out of the ball is not held (its points outside would be missed)
    assert not near.holds(np.array([0.3, 0, 0]), 0.25)


def test_centroid_of_nothing_is_none() -> None:
    c, n = centroid(np.zeros((5, 3)), np.zeros(5, bool))
    assert c is None and n == 0


def test_line_fit_finds_the_long_axis() -> None:
    rng = np.random.default_rng(0)
    xy = np.stack([rng.uniform(-0.2, 0.2, 400), rng.normal(0, 0.02, 400)], 1)
    ang = np.radians(30)
    R = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    d, along, across = line_fit_2d(xy @ R.T)
    assert abs(abs(d @ R[:, 0]) - 1) < 1e-3
    assert along > 3 * across


def test_kmeans_splits_two_blobs() -> None:
    rng = np.random.default_rng(1)
    a = rng.normal([0.3, 0, 1], 0.03, (100, 3))
    b = rng.normal([-0.3, 0, 1], 0.03, (60, 3))
    centres, lab = kmeans2(np.vstack([a, b]), np.array([[0.1, 0, 1], [-0.1, 0, 1]]))
    assert np.allclose(centres[0], [0.3, 0, 1], atol=0.02) and np.allclose(centres[1], [-0.3, 0, 1], atol=0.02)
    assert lab[:100].sum() == 0 and lab[100:].sum() == 60


def test_segment_distance_matches_brute_force() -> None:
    rng = np.random.default_rng(2)
    p = rng.uniform(-1, 1, (50, 3))
    a, b = np.array([0, 0, 0.0]), np.array([0.5, 0.2, 0.1])
    t = np.linspace(0, 1, 2001)
    line = a + np.outer(t, b - a)
    brute = ((p[:, None, :] - line[None]) ** 2).sum(-1).min(1)
    assert np.allclose(segment_dist2(p, a, b), brute, atol=1e-6)


def test_two_bone_holds_lengths_and_bends_towards_the_hint() -> None:
    root, end = np.zeros(3), np.array([0.4, 0, 0.0])
    mid, e = two_bone(root, end, np.array([0.2, 0.0, 0.3]), 0.3, 0.25)
    assert abs(np.linalg.norm(mid - root) - 0.3) < 1e-9
    assert abs(np.linalg.norm(e - mid) - 0.25) < 1e-9
    assert mid[2] > 0.1
    # out of reach: the end is pulled in, the limb straight
    mid, e = two_bone(root, np.array([1.0, 0, 0]), np.array([0.3, 0, 0.01]), 0.3, 0.25)
    assert np.linalg.norm(e - root) <= 0.55 + 1e-6


def test_root_validation_rejects_jumps_and_pushes_roots_apart() -> None:
    prev = np.array([[0.2, 0, 1.4], [-0.2, 0, 1.4]])
    new = np.array([[0.6, 0, 1.4], [-0.2, 0, 1.41]])
    out, over = validate_roots(new, prev, np.array([0.01, 0, 0]), max_jump=0.08, min_separation=0.2)
    assert over.tolist() == [True, False]
    assert np.allclose(out[0], [0.21, 0, 1.4])
    out, _ = validate_roots(np.array([[0.05, 0, 1.4], [-0.05, 0, 1.4]]), np.array([[0.05, 0, 1.4], [-0.05, 0, 1.4]]),
                            np.zeros(3), max_jump=0.08, min_separation=0.2)
    assert abs(np.linalg.norm(out[0] - out[1]) - 0.2) < 1e-9



def test_clamped_root_catches_up_with_a_body_that_turned() -> None:
    """'hold' keeps a root that jumped at its old place moved with the neck, frame after frame, however far the
    new estimate is (the rigid shoulders of a turned torso never came back: arms_bend, 21 cm off); 'clamp'
    moves it at most max_jump a frame towards the new estimate, so it arrives."""
    prev = np.array([[0.2, 0, 1.4], [-0.2, 0, 1.4]])
    turned = np.array([[0.0, 0.2, 1.4], [0.0, -0.2, 1.4]])  # the torso turned 90 degrees
    held, clamped = prev.copy(), prev.copy()
    for _ in range(10):
        held, over = validate_roots(turned, held, np.zeros(3), max_jump=0.08, min_separation=0.2)
        clamped, _ = validate_roots(turned, clamped, np.zeros(3), max_jump=0.08, min_separation=0.2, mode="clamp")
    assert over.all() and np.allclose(held, prev)
    assert np.allclose(clamped, turned)
    # one step: from the neck-moved old place, max_jump along the way to the new one
    out, over = validate_roots(turned, prev, np.array([0.01, 0, 0]), max_jump=0.08, min_separation=0.2, mode="clamp")
    start = prev + [0.01, 0, 0]
    assert over.all()
    assert np.allclose(np.linalg.norm(out - start, axis=1), 0.08)
    assert np.allclose(np.cross(out - start, turned - start), 0.0)
    with pytest.raises(ValueError, match="mode"):
        validate_roots(turned, prev, np.zeros(3), max_jump=0.08, min_separation=0.2, mode="drop")

def test_best_limb_mode_unfolds_a_forearm_that_was_tracked_folded() -> None:
    """A straight arm whose last-frame forearm direction points back at the shoulder (a fold)."""
    from bodypad.pipeline.fit.limbs import fit_limb, segment_dist2

    from .body import occupancy, skeleton

    j = skeleton(left_arm=((-1, 0, 0.001), (-1, 0, 0.001)), right_arm=((1, 0, 0.001), (1, 0, 0.001)))
    pts = occupancy(j).centres
    sh, el, ha = j[J["left_shoulder"]], j[J["left_elbow"]], j[J["left_hand"]]
    arm = pts[(segment_dist2(pts, sh, ha) <= 0.07 ** 2) & (pts[:, 0] < sh[0] - 0.03)]
    L1, L2 = np.linalg.norm(el - sh), np.linalg.norm(ha - el)
    out = np.array([-1.0, 0.0, 0.0])
    folded = (out, np.array([0.8, 0.0, 0.6]))  # forearm turned back and up, as after a fold
    kw = dict(L1=L1, L2=L2, R1=0.045, R2=0.035, offset=0.05, prev_dirs=folded)
    best = fit_limb(arm, sh, out, mode="best", **kw)
    assert np.linalg.norm(best.end - ha) < 0.05
    assert np.linalg.norm(best.mid - el) < 0.05


def test_head_top_anchor_lifts_a_sunken_head_to_one_radius_below_the_top() -> None:
    """A head estimate sunk towards the shoulders moves back up along the spine; a right one stays."""
    from bodypad.pipeline.fit.torso import anchor_head_top

    from .body import occupancy, skeleton

    j = skeleton()
    pts = occupancy(j).centres
    free = np.ones(len(pts), bool)
    head = j[J["head"]]
    top = float(pts[np.linalg.norm(pts[:, :2] - head[:2], axis=1) < 0.03, 2].max())
    r = top - head[2]  # the body's own head radius, so the right answer is the true head centre
    up = np.array([0.0, 0.0, 1.0])
    sunk = head - up * 0.06
    assert abs(anchor_head_top(pts, free, sunk, up, r) - 0.06) < 0.021
    assert abs(anchor_head_top(pts, free, head, up, r)) < 0.021


def test_knee_recentre_undoes_the_pull_of_phantom_volume_between_the_thighs() -> None:
    """Thighs joined by a slab of phantom voxels: the segment centroid pulls the knee inwards, the knee region does not."""
    from bodypad.pipeline.fit.limbs import fit_limb

    from .body import GRID, occupancy, skeleton

    j = skeleton()
    pts = occupancy(j).centres
    hip, knee = j[J["left_hip"]], j[J["left_knee"]]
    # phantom: fill the gap between the thighs from 3 cm below the crotch to 10 cm above the knees
    c = GRID.centres()
    gap = (np.abs(c[:, 0]) < abs(hip[0])) & (np.abs(c[:, 1]) < 0.06) & (c[:, 2] > knee[2] + 0.10) & (c[:, 2] < hip[2] - 0.03)
    pts = np.unique(np.vstack([pts, c[gap]]), axis=0)
    leg = pts[(np.sign(pts[:, 0]) == np.sign(hip[0])) & (pts[:, 2] < hip[2] + 0.02)]
    L1 = float(np.linalg.norm(knee - hip))
    L2 = float(np.linalg.norm(j[J["left_foot"]] - knee))
    down = np.array([0.0, 0.0, -1.0])
    kw = dict(L1=L1, L2=L2, R1=0.08, R2=0.05, offset=0.08, prev_dirs=(down, down))
    plain = fit_limb(leg, hip, down, **kw)
    recentred = fit_limb(leg, hip, down, mid_recentre=2.0, **kw)
    assert np.linalg.norm(plain.mid - knee) > 0.02  # the phantom does pull the plain fit
    assert np.linalg.norm(recentred.mid - knee) < 0.5 * np.linalg.norm(plain.mid - knee)


def test_torso_line_takes_a_neck_placed_ahead_of_a_bending_trunk_back_onto_it() -> None:
    """The paper turns the torso axis about the neck, so a neck placed 6 cm ahead of a trunk bent 25 degrees
    stays ahead and the pelvis goes off behind; the halves' centroid line puts both back on the trunk."""
    from bodypad.pipeline.fit.torso import centre_torso_line, refine_torso_axis

    from .body import occupancy, skeleton

    j = skeleton(bend_deg=25.0)
    pts = occupancy(j).centres
    free = np.ones(len(pts), bool)
    neck, pelvis = j[J["neck"]], j[J["pelvis"]]
    length = float(np.linalg.norm(neck - pelvis))
    fwd = np.array([0.0, 1.0, 0.0])
    off = neck + 0.06 * fwd
    true_axis = (pelvis - neck) / length

    def off_trunk(p):  # distance from the true neck-pelvis line
        d = p - neck
        return float(np.linalg.norm(d - (d @ true_axis) * true_axis))

    axis, _ = refine_torso_axis(pts, free, off, np.array([0, 0, -1.0]), length, 0.16)
    assert off_trunk(off + axis * length) > 0.03  # pivoting about a wrong neck: the pelvis is off the trunk
    n2, a2 = centre_torso_line(pts, free, off, axis, length, 0.16)
    assert off_trunk(n2) < 0.012 and off_trunk(n2 + a2 * length) < 0.012, (off_trunk(n2), off_trunk(n2 + a2 * length))
    assert float(a2 @ true_axis) > np.cos(np.radians(3.0))
    # nothing in the cylinder: unchanged
    n3, a3 = centre_torso_line(pts, np.zeros(len(pts), bool), off, axis, length, 0.16)
    assert np.allclose(n3, off) and np.allclose(a3, axis)


def _hull_section(theta_deg: float, cams: np.ndarray, a: float = 0.19, b: float = 0.12, step: float = 0.01):
    """Grid points of the 2-D visual hull of an ellipse (semi-axes a, b, major axis at ``theta_deg``) seen
    from camera centres ``cams`` (K, 2): the points inside every camera's wedge of rays that meet it."""
    th = np.radians(theta_deg)
    e1, e2 = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
    g = np.arange(-0.45, 0.45 + 1e-9, step)
    xy = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    keep = np.ones(len(xy), bool)
    t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    rim = np.outer(np.cos(t), e1 * a) + np.outer(np.sin(t), e2 * b)
    for c in cams:
        base = np.arctan2(-c[1], -c[0])
        wrap = lambda v: (np.arctan2(v[:, 1], v[:, 0]) - base + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
        r = wrap(rim - c)
        ang = wrap(xy - c)
        keep &= (ang >= r.min()) & (ang <= r.max())
    return xy[keep]


def test_tangent_direction_undoes_the_four_view_hulls_turn_of_the_torso_line() -> None:
    """A 4-view hull's section of an ellipse is the polygon the cameras' grazing rays cut out; its
    least-squares line turns towards the polygon's corners. The ellipse tangent to those rays does not."""
    from bodypad.pipeline.fit.torso import tangent_direction

    cams = np.array([[1.84, 1.54], [-1.54, 1.84], [-1.2, -2.08], [2.08, -1.2]])  # the synthetic rig's 4 views
    worst_line, worst_tangent = 0.0, 0.0
    for theta in range(0, 180, 15):
        sec = _hull_section(theta, cams)
        true = np.array([np.cos(np.radians(theta)), np.sin(np.radians(theta))])
        off = lambda d: np.degrees(np.arccos(min(1.0, abs(float(d @ true)))))  # noqa: E731
        worst_line = max(worst_line, off(line_fit_2d(sec)[0]))
        t = tangent_direction(sec, cams, 0.005)
        assert t is not None
        worst_tangent = max(worst_tangent, off(t))
    assert worst_line > 5.0, worst_line          # the bias the tangents are for
    assert worst_tangent < 2.0, worst_tangent
    # too few cameras, or one inside the section: no answer (the caller keeps the line)
    assert tangent_direction(_hull_section(0, cams), cams[:2], 0.005) is None
    assert tangent_direction(_hull_section(0, cams), np.array([[0.1, 0.0], *cams[1:]]), 0.005) is None


def test_a_forearm_folded_across_the_chest_turns_the_torsos_lateral_less_without_it() -> None:
    """A forearm held across the front of the chest lengthens the upper slab diagonally and turns its line
    (15 degrees here); without last frame's forearms (``exclude``) the turn is halved (the upper arm in
    front of the chest is still counted)."""
    from bodypad.pipeline.fit.torso import measure_torso

    from .body import GRID, occupancy, skeleton

    j = skeleton(right_arm=((0.2, 1, -0.6), (-1, -0.3, 0.3)))  # elbow in front of the waist, hand at the chest
    pts = occupancy(j, GRID).centres
    neck, pelvis = j[J["neck"]], j[J["pelvis"]]
    length = float(np.linalg.norm(pelvis - neck))
    axis = (pelvis - neck) / length
    free = np.ones(len(pts), bool)
    off = lambda d: np.degrees(np.arccos(min(1.0, abs(float(d[0])))))  # noqa: E731  (true lateral: x)
    plain = measure_torso(pts, free, neck, axis, length, gate_radius=0.3, bin_m=0.02)
    segs = [(j[J[f"{s}_elbow"]], j[J[f"{s}_hand"]], 0.08) for s in ("left", "right")]
    clean = measure_torso(pts, free, neck, axis, length, gate_radius=0.3, bin_m=0.02, exclude=segs)
    assert off(plain.lateral) > 12.0, off(plain.lateral)
    assert off(clean.lateral) < 0.6 * off(plain.lateral), (off(plain.lateral), off(clean.lateral))


def test_a_retry_that_goes_elsewhere_needs_more_support_the_further_it_goes() -> None:
    from bodypad.pipeline.fit.limbs import takes_retry

    # the woman's Y-pose (docs/fitting.md): 528 voxels 0.55 m away (~0.9 limb lengths) against 516
    assert takes_retry(516, 528, 0.9, margin=0.0)                # the old rule went into the phantom
    assert not takes_retry(516, 528, 0.9, margin=0.05)
    assert takes_retry(516, 600, 0.9, margin=0.05)               # clearly better: a lagging fit catches up
    assert takes_retry(516, 517, 0.0, margin=0.05)               # a refinement in place: kept as before
    assert not takes_retry(516, 516, 0.0, margin=0.05)


def _leg_section(y_centre: float, r: float, *, inner_to: float | None = None, outer_to: float | None = None) -> np.ndarray:
    """Voxel centres (20 mm) of a vertical limb of radius ``r`` at lateral y = ``y_centre`` (z 0.4-0.7 m), with
    phantom volume 1.2 r deep filling in towards y = ``inner_to`` (the hull between the legs) or out to
    ``outer_to`` (loose clothes)."""
    g = np.arange(-0.4, 0.4, 0.02) + 0.01
    x, y, z = np.meshgrid(g, g, np.arange(0.4, 0.7, 0.02) + 0.01, indexing="ij")
    p = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    body = np.hypot(p[:, 0], p[:, 1] - y_centre) <= r
    if inner_to is not None:
        body |= (np.abs(p[:, 0]) <= 0.6 * r) & (p[:, 1] >= inner_to) & (p[:, 1] <= y_centre)
    if outer_to is not None:
        body |= (np.abs(p[:, 0]) <= 0.6 * r) & (p[:, 1] >= y_centre) & (p[:, 1] <= outer_to)
    return p[body]


@pytest.mark.parametrize("true_y", [0.100, 0.105, 0.110, 0.115])  # the limb's axis at four places within a voxel
def test_the_outer_edge_takes_a_knee_out_of_the_phantom_between_the_legs(true_y: float) -> None:
    from bodypad.pipeline.fit.limbs import outer_edge_shift

    r, out = 0.056, np.array([0.0, 1.0, 0.0])
    pts = _leg_section(true_y, r, inner_to=0.0)        # the hull fills the gap between the legs
    knee = np.array([0.0, true_y, 0.55])
    knee[1] = centroid(pts, in_sphere(pts, knee, 2 * r))[0][1]  # where a sphere's centroid puts it
    assert true_y - knee[1] >= 0.014                    # pulled inwards
    moved = knee[1] + outer_edge_shift(pts, knee, out, r, pad=0.01)
    assert abs(moved - true_y) <= 0.012                 # back to within about half a voxel of the limb's axis
    # a clean limb stays where it is (to about half a voxel), the other side's limb likewise by its own outward
    clean = _leg_section(true_y, r)
    at = np.array([0.0, true_y, 0.55])
    assert abs(outer_edge_shift(clean, at, out, r, pad=0.01)) <= 0.012
    flip = np.array([1.0, -1.0, 1.0])
    assert outer_edge_shift(clean * flip, at * flip, -out, r, pad=0.01) == pytest.approx(
        outer_edge_shift(clean, at, out, r, pad=0.01))


def test_the_outer_edge_shift_is_bounded_and_needs_voxels() -> None:
    from bodypad.pipeline.fit.limbs import outer_edge_shift

    r, out = 0.056, np.array([0.0, 1.0, 0.0])
    baggy = _leg_section(0.10, r, outer_to=0.60)        # loose clothes far outside: out by the upper limit at most
    assert 0.02 < outer_edge_shift(baggy, np.array([0.0, 0.10, 0.55]), out, r, pad=0.01) <= 0.05
    assert outer_edge_shift(baggy[:4], baggy[0], out, r, pad=0.01) == 0.0


@pytest.mark.parametrize("r", [0.04, 0.056, 0.08])  # a bare elbow, a knee, a loose sleeve
@pytest.mark.parametrize("true_y", [0.100, 0.110])
def test_the_cross_section_radius_measures_a_limb_wider_than_its_prior(r: float, true_y: float) -> None:
    from bodypad.pipeline.fit.limbs import cross_section_radius

    pts, prior = _leg_section(true_y, r), 0.04  # the stature's guess: a bare elbow
    joint, bone, out = np.array([0.0, true_y, 0.55]), np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    got = cross_section_radius(pts, joint, bone, out, prior, pad=0.01)
    assert got is not None and abs(got - r) <= 0.012    # within about half a voxel, however wide the limb
    # a voxel beyond the joint (a palm, a bent forearm), far along the bone or far off it does not count
    far = np.vstack([pts, [[0.0, true_y + 0.09, 0.575], [0.0, true_y, 0.9], [0.0, true_y + 0.5, 0.55]]])
    assert cross_section_radius(far, joint, bone, out, prior, pad=0.01) == pytest.approx(got)
    assert cross_section_radius(pts[:5], joint, bone, out, prior, pad=0.01) is None  # too few voxels


def test_tangents_past_the_gate_are_kept_where_the_lines_turn_has_been_learnt() -> None:
    """A broad, loosely clothed trunk: its 4-view hull's line is 13 degrees off, past the 10 degree gate, so the
    line was used every frame (the broad man's lateral: 9 degrees off all session). Where the line's turn
    from the tangents has been learnt (``tangent_centre_deg``), tangents that far off are kept within the
    band around it; a turn the learnt one does not explain, or one past the outer limit, is refused."""
    from bodypad.pipeline.fit.torso import measure_torso

    cams2 = np.array([[1.84, 1.54], [-1.54, 1.84], [-1.2, -2.08], [2.08, -1.2]])
    theta = np.radians(110.0)
    true = np.array([np.cos(theta), np.sin(theta), 0.0])
    sec = _hull_section(110.0, cams2, a=0.24, b=0.16, step=0.02)
    length, neck = 0.55, np.array([0.0, 0.0, 1.4])
    z = np.arange(neck[2] - 0.95 * length, neck[2] - 0.05 * length, 0.02)
    pts = np.array([[x, y, zz] for zz in z for x, y in sec])
    cams = np.column_stack([cams2, np.full(4, 1.2)])
    off = lambda v: np.degrees(np.arccos(min(1.0, abs(float(v @ true)))))  # noqa: E731

    def shape(centre, turn_max=20.0):
        return measure_torso(pts, np.ones(len(pts), bool), neck, np.array([0.0, 0.0, -1.0]), length, gate_radius=0.3,
                             bin_m=0.02, prev_lateral=true, cameras=cams, tangent_max_deg=10.0,
                             tangent_centre_deg=centre, tangent_band_deg=4.0, tangent_turn_max_deg=turn_max)

    plain = shape(None)
    turn = plain.tangent_turn_deg
    assert turn is not None and abs(turn) > 10.0     # reported, to learn from
    assert off(plain.lateral) > 10.0                 # the gate refuses the tangents: the line's turn
    assert off(shape(turn + 3.0).lateral) < 2.0      # a learnt turn within the band: the tangents
    assert off(shape(turn + 6.0).lateral) > 10.0     # outside it: the line
    assert off(shape(turn, turn_max=abs(turn) - 1).lateral) > 10.0  # past the outer limit: never
    assert shape(turn, turn_max=abs(turn) - 1).tangent_turn_deg is None


def _shank(axis_xy: tuple[float, float], r: float, z: tuple[float, float], vox: float = 0.02) -> np.ndarray:
    """Voxel centres (a 20 mm grid) of a vertical cylinder of radius r about the line through axis_xy."""
    g = np.arange(-0.4, 0.4 + 1e-9, vox) + vox / 2
    zz = np.arange(z[0], z[1] + 1e-9, vox) + vox / 2
    x, y, zc = np.meshgrid(g, g, zz, indexing="ij")
    p = np.stack([x.ravel(), y.ravel(), zc.ravel()], 1)
    return p[np.hypot(p[:, 0] - axis_xy[0], p[:, 1] - axis_xy[1]) <= r]


@pytest.mark.parametrize("axis_x", [0.0, 0.005, 0.01, 0.015])  # the shank's axis at four places within a voxel
def test_the_end_section_takes_a_foot_out_of_the_phantom_behind_the_calf(axis_x: float) -> None:
    from bodypad.pipeline.fit.limbs import slab_offset

    r = 0.045
    shank = _shank((axis_x, 0.0), r, (0.10, 0.50))
    g = shank[(shank[:, 2] > 0.2) & (shank[:, 2] < 0.4)]
    phantom = np.vstack([g - [k * 0.02, 0, 0] for k in range(1, 6)])        # 10 cm of phantom behind the calf (−x)
    toes = _shank((axis_x + 0.08, 0.0), 0.04, (0.0, 0.06))                   # the foot beyond the ankle, forward
    pts = np.unique(np.vstack([shank, phantom, toes]).round(6), axis=0)
    knee, ankle_true = np.array([axis_x, 0.0, 0.50]), np.array([axis_x, 0.0, 0.10])
    # the sphere steps' direction: the knee towards the centroid of the whole shank, as long as the bone
    c = pts[(pts[:, 2] > 0.1) & (pts[:, 2] < 0.5)].mean(axis=0)
    foot = knee + unit(c - knee) * 0.40
    assert np.linalg.norm(foot - ankle_true) > 0.03                          # pulled back by the phantom
    bone = unit(foot - knee)
    moved = foot + slab_offset(pts, foot, bone, r, along=(-1.0, 0.0))
    moved = knee + unit(moved - knee) * 0.40                                  # bone length held, as the tracker does
    assert np.linalg.norm(moved - ankle_true) <= 0.012                       # back onto the ankle, within ~half a voxel
    # a clean shank leaves the foot where it is; too few voxels move nothing
    clean = _shank((axis_x, 0.0), r, (0.10, 0.50))
    assert np.linalg.norm(slab_offset(clean, ankle_true, np.array([0.0, 0.0, -1.0]), r)) <= 0.006
    assert np.array_equal(slab_offset(clean[:4], ankle_true, np.array([0.0, 0.0, -1.0]), r), np.zeros(3))
