"""The actor: a human-like body built around the 15 skeleton points.

The body is not the fitter's model (cylinders and a sphere): every body part
is a *solid* — the convex hull of one to three ellipsoids — so limbs taper
(a big sphere at the shoulder, a smaller one at the elbow), the torso has a
chest, a waist and hips of elliptical cross-section, the calf bulges, hands
and feet are flattened ellipsoids, the head is an ellipsoid with hair over
it (long hair down the back for the woman). Loose clothing (the broad man)
adds ``Subject.clothing_m`` to the clothed parts' radii.

Ellipsoid ``k`` is the set ``{c_k + A_k p : |p| ≤ 1}``; its columns of
``A_k`` are the semi-axis vectors (metres, world). Whatever the points'
source (scripts, a motion file, BVH), bone lengths come from the points and
girths from the subject.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bodypad.models.skeleton import JOINT_INDEX
from bodypad.synthetic.subjects import Subject

__all__ = ["PART_NAMES", "PART_INDEX", "ActorGeometry", "Actor"]

PART_NAMES: tuple[str, ...] = (
    "head", "hair", "neck", "torso",
    "left_upper_arm", "left_lower_arm", "left_hand",
    "right_upper_arm", "right_lower_arm", "right_hand",
    "left_upper_leg", "left_lower_leg", "left_foot",
    "right_upper_leg", "right_lower_leg", "right_foot",
)
"""Body-part labels of the part-label masks (index = label value; −1 = background)."""

PART_INDEX: dict[str, int] = {n: i for i, n in enumerate(PART_NAMES)}
_J = JOINT_INDEX


@dataclass(frozen=True)
class ActorGeometry:
    """The body in one frame as ellipsoids grouped into solids (arrays, metres, world).

    ``centres`` (E, 3); ``axes`` (E, 3, 3) semi-axis vectors as columns;
    ``solid`` (E,) int solid index of each ellipsoid; ``labels`` (S,) int part
    label of each solid; ``colours`` (S, 3) uint8 BGR.
    """

    centres: np.ndarray
    axes: np.ndarray
    solid: np.ndarray
    labels: np.ndarray
    colours: np.ndarray
    groups: tuple[np.ndarray, ...] = ()
    """Per solid, the indices of its ellipsoids (filled in by :class:`Actor`)."""

    @property
    def n_solids(self) -> int:
        return len(self.labels)

    def ellipsoids_of(self, s: int) -> np.ndarray:
        """Indices of the ellipsoids making solid ``s``."""
        return np.flatnonzero(self.solid == s)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two (3,) vectors (np.cross is slow for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else fallback


def _perp(v: np.ndarray, axis: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """``v`` made perpendicular to unit ``axis`` and normalised."""
    return _unit(v - (v @ axis) * axis, fallback)


class Actor:
    """Builds the body of ``subject`` around 15 points; optionally with other colours (a bystander)."""

    def __init__(self, subject: Subject, *, colours: dict[str, tuple[int, int, int]] | None = None) -> None:
        self.subject = subject
        self.colours = {**subject.colours, **(colours or {})}

    # --- girths (metres) ----------------------------------------------------------------
    def _r(self, frac: float, clothed: bool = True) -> float:
        S = self.subject
        return frac * S.H * S.girth + (S.clothing_m if clothed else 0.0)

    def radii(self) -> np.ndarray:
        """(15,) true body-part radius at each joint, metres (JOINT_NAMES order).

        head: mean semi-axis of the head; neck: the neck's radius; pelvis:
        mean half-width/half-depth of the hips; shoulder/elbow/hand: the
        upper arm at the shoulder, the arm at the elbow, the wrist;
        hip/knee/foot: the thigh at the hip, the knee, the ankle.
        """
        S = self.subject
        r = np.zeros(15)
        r[_J["head"]] = (0.046 + 0.056 + 0.065) / 3 * S.H
        r[_J["neck"]] = self._r(0.031, clothed=False)
        r[_J["pelvis"]] = 0.5 * (S.hips_half_width_f + S.hips_half_depth_f) * S.H * S.girth + S.clothing_m
        long = S.sleeves == "long"
        for side in ("left", "right"):
            r[_J[f"{side}_shoulder"]] = self._r(0.033)
            r[_J[f"{side}_elbow"]] = self._r(0.024, clothed=long) if long else self._r(0.023, clothed=False)
            r[_J[f"{side}_hand"]] = self._r(0.017, clothed=False)
            r[_J[f"{side}_hip"]] = self._r(0.050)
            r[_J[f"{side}_knee"]] = self._r(0.031)
            r[_J[f"{side}_foot"]] = self._r(0.020)
        return r

    # --- the body -----------------------------------------------------------------------
    def geometry(self, joints: np.ndarray) -> ActorGeometry:
        """The body around ``joints`` (15, 3) metres, world."""
        S = self.subject
        H, g = S.H, S.girth
        cl = S.clothing_m
        Jt = np.asarray(joints, float)
        Z = np.array([0.0, 0.0, 1.0])
        pelvis, neck, head = Jt[_J["pelvis"]], Jt[_J["neck"]], Jt[_J["head"]]
        u = _unit(neck - pelvis, Z)
        lat = (Jt[_J["left_shoulder"]] - Jt[_J["right_shoulder"]]) + (Jt[_J["left_hip"]] - Jt[_J["right_hip"]])
        l = _perp(lat, u, _perp(np.array([0.0, 1.0, 0.0]), u, np.array([1.0, 0.0, 0.0])))
        f = _cross(l, u)
        l_hip = _perp(Jt[_J["left_hip"]] - Jt[_J["right_hip"]], u, l)
        f_hip = _cross(l_hip, u)
        # upright, yawed frame of the pelvis (feet point along F)
        F = _perp(f_hip, Z, _perp(f, Z, np.array([1.0, 0.0, 0.0])))

        cents: list[np.ndarray] = []
        axes: list[np.ndarray] = []
        solid: list[int] = []
        labels: list[int] = []
        cols: list[tuple[int, int, int]] = []

        def add_solid(part: str, colour: str, ells: list[tuple[np.ndarray, np.ndarray]]) -> None:
            s = len(labels)
            labels.append(PART_INDEX[part])
            cols.append(self.colours.get(colour, (128, 128, 128)))
            for c, A in ells:
                cents.append(c)
                axes.append(A)
                solid.append(s)

        def ell(c: np.ndarray, e1: np.ndarray, e2: np.ndarray, e3: np.ndarray, a: float, b: float, cc: float):
            return c, np.stack([e1 * a, e2 * b, e3 * cc], axis=1)

        def sph(c: np.ndarray, r: float):
            return c, np.eye(3) * r

        top = "top"
        # torso: hips, waist, chest and the shoulder girdle, joined pairwise into hulls
        T = S.torso_m
        hips = ell(pelvis - 0.025 * H * u - 0.008 * H * f_hip, l_hip, f_hip, u,
                   S.hips_half_width_f * H * g + cl, S.hips_half_depth_f * H * g + cl, 0.075 * H)
        waist = ell(pelvis + 0.45 * T * u, l, f, u, S.waist_half_width_f * H * g + cl,
                    S.waist_half_depth_f * H * g + cl, 0.05 * H)
        chest = ell(pelvis + 0.72 * T * u + 0.004 * H * f, l, f, u, S.chest_half_width_f * H * g + cl,
                    S.chest_half_depth_f * H * g + cl, 0.06 * H)
        girdle = ell(neck - 0.032 * H * u, l, f, u, S.shoulder_half_f * H + 0.012 * H * g + cl,
                     0.042 * H * g + cl, 0.026 * H)
        add_solid("torso", "bottom" if not S.loose_clothing else top, [hips, waist])
        add_solid("torso", top, [waist, chest])
        add_solid("torso", top, [chest, girdle])
        # neck and head
        u_h = _unit(head - neck, u)
        f_h = _perp(f, u_h, f)
        l_h = _cross(u_h, f_h)
        add_solid("neck", "skin", [sph(neck - 0.01 * H * u, self._r(0.031, False)),
                                   sph(head - 0.035 * H * u_h, self._r(0.029, False))])
        add_solid("head", "skin", [ell(head, l_h, f_h, u_h, 0.046 * H, 0.056 * H, 0.065 * H)])
        cap = ell(head + 0.012 * H * u_h - 0.008 * H * f_h, l_h, f_h, u_h, 0.049 * H, 0.056 * H, 0.060 * H)
        if S.long_hair:
            add_solid("hair", "hair", [cap, ell(neck - 0.10 * H * u - 0.045 * H * f, l, f, u, 0.062 * H, 0.02 * H, 0.03 * H)])
        else:
            add_solid("hair", "hair", [cap])
        # arms
        long = S.sleeves == "long"
        for side, sgn in (("left", 1.0), ("right", -1.0)):
            sh, el, wr = Jt[_J[f"{side}_shoulder"]], Jt[_J[f"{side}_elbow"]], Jt[_J[f"{side}_hand"]]
            add_solid(f"{side}_upper_arm", top, [sph(sh, self._r(0.033)), sph(el, self._r(0.024))])
            add_solid(f"{side}_lower_arm", top if long else "skin",
                      [sph(el, self._r(0.023, long)), sph(wr, self._r(0.017, False))])
            d = _unit(wr - el, -u)
            w = _perp(sgn * f if abs(d @ l) > 0.9 else l, d, f)
            n = _cross(d, w)
            add_solid(f"{side}_hand", "skin", [sph(wr + 0.015 * H * d, 0.019 * H * g),
                                                ell(wr + 0.062 * H * d, d, w, n, 0.040 * H, 0.025 * H * g, 0.012 * H * g)])
        # legs
        for side in ("left", "right"):
            hp, kn, an = Jt[_J[f"{side}_hip"]], Jt[_J[f"{side}_knee"]], Jt[_J[f"{side}_foot"]]
            add_solid(f"{side}_upper_leg", "bottom", [sph(hp, self._r(0.050)), sph(kn, self._r(0.032))])
            dsh = _unit(an - kn, -Z)
            fs = _perp(F, dsh, f)
            calf = kn + 0.33 * (an - kn) - 0.008 * H * fs
            add_solid(f"{side}_lower_leg", "bottom", [sph(kn, self._r(0.031)), sph(calf, self._r(0.034)),
                                                      sph(an, self._r(0.020))])
            ws = _cross(dsh, fs)
            add_solid(f"{side}_foot", "shoes", [sph(an + 0.018 * H * dsh - 0.01 * H * fs, 0.022 * H),
                                                 ell(an + 0.025 * H * dsh + 0.075 * H * fs, fs, ws, dsh,
                                                     0.045 * H, 0.028 * H, 0.014 * H)])
        sol = np.asarray(solid, int)
        return ActorGeometry(
            centres=np.asarray(cents, float), axes=np.asarray(axes, float), solid=sol,
            labels=np.asarray(labels, np.int8), colours=np.asarray(cols, np.uint8),
            groups=tuple(np.flatnonzero(sol == s) for s in range(len(labels))),
        )
