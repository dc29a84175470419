"""The three subjects differ in stature and girth as specified, measured on their bodies and silhouettes."""

from __future__ import annotations

import math

import numpy as np

from bodypad.synthetic import PART_NAMES, Phase, World
from bodypad.synthetic.actor import PART_INDEX


def _extent(geom, parts: tuple[str, ...], axis: int, sign: float) -> float:
    ids = [PART_INDEX[p] for p in parts]
    vals = []
    for s, idx in enumerate(geom.groups):
        if geom.labels[s] in ids:
            for e in idx:
                vals.append(sign * geom.centres[e, axis] + np.linalg.norm(geom.axes[e][axis]))
    return sign * max(vals)


def _ellipse_perimeter(a: float, b: float) -> float:
    h = ((a - b) / (a + b)) ** 2
    return math.pi * (a + b) * (1 + 3 * h / (10 + math.sqrt(4 - 3 * h)))


def _measure(subject: str) -> dict[str, float]:
    w = World(subject, motion=[Phase("arms_down", 2.0)], seconds=0.5, scenario=(), size=(320, 240))
    j = w.truth_joints()[5]
    geom = w.actor.geometry(j)
    top = _extent(geom, ("head", "hair"), 2, 1.0)
    sole = _extent(geom, ("left_foot", "right_foot"), 2, -1.0)
    # girth of each torso ellipsoid's horizontal cross-section (hips, waist, chest, shoulders)
    tor = [e for s, idx in enumerate(geom.groups) if geom.labels[s] == PART_INDEX["torso"] for e in idx]
    tor = sorted({round(float(geom.centres[e, 2]), 6): e for e in tor}.values(), key=lambda e: geom.centres[e, 2])
    girth = [_ellipse_perimeter(np.linalg.norm(geom.axes[e][:, 0]), np.linalg.norm(geom.axes[e][:, 1])) for e in tor]
    truth = w.truth(5)
    area = float(np.mean([m.sum() for m in truth.player_masks]))
    hair_low = _extent(geom, ("hair",), 2, -1.0)
    return {"stature": top - sole, "hips": girth[0], "waist": girth[1], "chest": girth[2], "area": area,
            "hair_below_neck": j[1, 2] - hair_low, "sole": sole}


def test_subjects_differ_in_stature_and_girth_as_specified() -> None:
    m = {s: _measure(s) for s in ("woman", "man", "broad_man")}
    for s, h in (("woman", 1.60), ("man", 1.72), ("broad_man", 1.85)):
        assert abs(m[s]["stature"] - h) < 0.025, (s, m[s]["stature"])
        assert abs(m[s]["sole"]) < 0.01, "standing on the floor"
    # broader man: every torso girth ≥ 12 % above the man's, and a bigger silhouette
    for k in ("hips", "waist", "chest"):
        assert m["broad_man"][k] > 1.12 * m["man"][k], k
    assert m["broad_man"]["area"] > 1.3 * m["man"]["area"] > 1.3 * 0.9 * m["woman"]["area"]
    # the woman: a narrower waist than the man, wider hips relative to her waist
    assert m["woman"]["waist"] < 0.9 * m["man"]["waist"]
    assert m["woman"]["hips"] / m["woman"]["waist"] > 1.1 * m["man"]["hips"] / m["man"]["waist"]
    # long hair falls below the neck; the men's does not
    assert m["woman"]["hair_below_neck"] > 0.1
    assert m["man"]["hair_below_neck"] < 0 and m["broad_man"]["hair_below_neck"] < 0


def test_girths_are_anthropometric() -> None:
    """Waist and chest girths in the range of adult anthropometry (ANSUR-like), metres."""
    m = {s: _measure(s) for s in ("woman", "man", "broad_man")}
    assert 0.62 < m["woman"]["waist"] < 0.85 and 0.85 < m["woman"]["hips"] < 1.10
    assert 0.75 < m["man"]["waist"] < 0.95 and 0.88 < m["man"]["chest"] < 1.08
    assert 0.95 < m["broad_man"]["waist"] < 1.30


def test_part_names_cover_the_body() -> None:
    assert len(PART_NAMES) == len(set(PART_NAMES)) and {"head", "torso", "left_hand", "right_foot"} <= set(PART_NAMES)
