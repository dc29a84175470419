"""The truth masks against an independent check: the actor's body sampled densely and projected."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from bodypad.synthetic import Phase, World
from surface import surface_points


def _pixels(cam, pts: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    uv = np.round(cam.project(pts)).astype(int)
    h, w = shape
    ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    return uv[ok]


@pytest.mark.parametrize("subject,pose", [("woman", "hands_head"), ("man", "bow"), ("broad_man", "ypose"),
                                          ("man", "left_leg_forward"), ("woman", "sticky_arms")])
def test_player_mask_matches_sampled_body(subject: str, pose: str) -> None:
    world = World(subject, motion=[Phase(pose, 2.0)], seconds=1.0, scenario=())
    truth = world.truth(10)
    geom = world.actor.geometry(truth.joints)
    rng = np.random.default_rng(1)
    surf, owner = surface_points(geom, rng, per_ellipsoid=2000)
    for c, cam in enumerate(world.cameras):
        mask = truth.player_masks[c]
        uv = _pixels(cam, surf, mask.shape)
        assert len(uv) > 0.9 * len(surf), "the body should be in view"
        outside = ~mask[uv[:, 1], uv[:, 0]]
        assert outside.sum() == 0, f"{cam.name}: {outside.sum()} of {len(uv)} surface points fall outside the mask"
        # the sampled points' fill: each solid is convex, so its fill is the hull of its projected samples
        fill = np.zeros(mask.shape, np.uint8)
        proj = cam.project(surf)
        for s in range(geom.n_solids):
            pts = proj[owner == s].astype(np.float32)
            cv2.fillConvexPoly(fill, cv2.convexHull(pts).round().astype(np.int32), 1)
        margin = cv2.dilate(fill, np.ones((5, 5), np.uint8)).astype(bool)  # 2 pixels
        extra = mask & ~margin
        assert extra.sum() == 0, f"{cam.name}: mask has {extra.sum()} pixels beyond the body's fill + 2 px"
        assert mask.sum() <= 1.25 * fill.sum(), "the mask is much larger than the body"


def test_true_joints_project_inside_true_masks() -> None:
    world = World("woman", motion="session", size=(320, 240), seconds=40.0)
    checked = 0
    for i in range(50, world.n_frames, 37):
        truth = world.truth(i)
        if not truth.player_present:
            continue
        for c, cam in enumerate(world.cameras):
            uv = cam.project(truth.joints)
            px = np.round(uv).astype(int)
            inside = cam.in_image(uv)
            hit = truth.player_masks[c][px[inside, 1], px[inside, 0]]
            assert hit.all(), f"frame {i} {cam.name}: joints {np.flatnonzero(inside)[~hit]} outside the mask"
            checked += int(inside.sum())
    assert checked > 500


def test_part_labels_partition_the_mask_and_name_the_right_parts() -> None:
    from bodypad.synthetic import PART_NAMES

    world = World("man", motion=[Phase("tpose", 2.0)], seconds=1.0, scenario=())
    truth = world.truth(5)
    for c, cam in enumerate(world.cameras):
        lab = truth.part_labels[c]
        assert lab.dtype == np.int8
        assert np.array_equal(lab >= 0, truth.player_masks[c])
        # a hand joint's pixel belongs to that arm (forearm or hand), the head's to the head or hair
        for joint, parts in (("left_hand", ("left_lower_arm", "left_hand")), ("head", ("head", "hair")),
                             ("right_hand", ("right_lower_arm", "right_hand"))):
            from bodypad.models.skeleton import JOINT_INDEX

            u, v = np.round(cam.project(truth.joints[[JOINT_INDEX[joint]]])[0]).astype(int)
            assert PART_NAMES[lab[v, u]] in parts + ("torso",), (cam.name, joint, PART_NAMES[lab[v, u]])
