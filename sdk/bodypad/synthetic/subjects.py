"""The three built-in synthetic subjects: anthropometric bodies and their clothes.

Segment lengths and heights are fractions of stature H after Drillis &
Contini / Winter (*Biomechanics and Motor Control of Human Movement*, fig.
4.1): shoulder 0.818 H, hip joint 0.52 H, knee 0.285 H, ankle 0.039 H, upper
arm 0.186 H, forearm 0.146 H, hand 0.108 H, foot 0.152 H — the table the
fitter's body model starts from (``bodypad.pipeline.fit.model.PROPORTIONS``).
No real player follows it: each subject has its own knee height (the leg's
thigh / shank split; the hip height and so the stature stay) and arm segments,
2–4 % off the table (measured cost on the fitter: docs/fitting.md, fifth
session). Girths (semi-axes
of the torso's cross-sections, limb radii) are fractions of H too, scaled by
a per-subject ``girth`` factor; the broad man also wears loose clothing that
adds to them. All lengths are metres.

Colours are BGR uint8 triples; some are chosen close to the room's colours
(see :mod:`bodypad.synthetic.room`) so that in some views the silhouette is
hard to cut out — as in a real living room.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from bodypad.errors import BodypadInputError

__all__ = ["Subject", "SUBJECTS", "get_subject", "SUBJECT_NAMES"]

BGR = tuple[int, int, int]


@dataclass(frozen=True)
class Subject:
    """One synthetic person.

    ``stature_m`` is the standing height H (floor to the top of the head).
    Fractions (``*_f``) multiply H. ``girth`` scales every cross-section;
    ``clothing_m`` is added to the radii of the clothed torso and limbs (loose
    clothing). ``colours`` maps a garment/skin key to BGR.
    """

    name: str
    stature_m: float
    girth: float = 1.0
    shoulder_half_f: float = 0.105   # half the distance between the shoulder joint centres
    knee_f: float = 0.285            # knee height standing (the thigh / shank split of the leg, whose length is fixed)
    upper_arm_f: float = 0.186
    forearm_f: float = 0.146
    hip_half_f: float = 0.052        # half the distance between the hip joint centres
    chest_half_width_f: float = 0.095
    chest_half_depth_f: float = 0.070
    waist_half_width_f: float = 0.085
    waist_half_depth_f: float = 0.064
    hips_half_width_f: float = 0.098
    hips_half_depth_f: float = 0.070
    long_hair: bool = False
    loose_clothing: bool = False
    clothing_m: float = 0.0
    sleeves: str = "short"           # "short" (forearms bare) or "long"
    colours: dict[str, BGR] = field(default_factory=dict)

    # --- segment lengths (metres) -------------------------------------------------------
    @property
    def H(self) -> float:
        return self.stature_m

    @property
    def pelvis_height_m(self) -> float:
        """Height of the hip joints' line when standing straight."""
        return 0.52 * self.H

    @property
    def ankle_height_m(self) -> float:
        return 0.039 * self.H

    @property
    def thigh_m(self) -> float:
        return (0.52 - self.knee_f) * self.H

    @property
    def shank_m(self) -> float:
        return (self.knee_f - 0.039) * self.H

    @property
    def torso_m(self) -> float:
        """Pelvis (hip line) → neck (base of the neck, top of the torso)."""
        return (0.835 - 0.52) * self.H

    @property
    def shoulder_drop_m(self) -> float:
        """How far the shoulder joint centres sit below the neck point."""
        return 0.035 * self.H

    @property
    def head_offset_m(self) -> float:
        """Neck point → head centre (head centre at 0.935 H)."""
        return 0.10 * self.H

    @property
    def upper_arm_m(self) -> float:
        return self.upper_arm_f * self.H

    @property
    def forearm_m(self) -> float:
        return self.forearm_f * self.H

    @property
    def hand_m(self) -> float:
        return 0.108 * self.H

    @property
    def foot_m(self) -> float:
        return 0.152 * self.H

    def colour(self, key: str) -> BGR:
        return self.colours.get(key, (128, 128, 128))


_SKIN_LIGHT: BGR = (150, 172, 214)
_SKIN_MID: BGR = (118, 146, 190)
_SKIN_TAN: BGR = (96, 124, 166)

SUBJECTS: dict[str, Subject] = {
    "woman": Subject(
        name="woman", stature_m=1.60, girth=0.94,
        shoulder_half_f=0.100, hip_half_f=0.056,
        knee_f=0.293, upper_arm_f=0.180, forearm_f=0.141,  # longer shanks, shorter arms than the table
        chest_half_width_f=0.090, chest_half_depth_f=0.070,
        waist_half_width_f=0.080, waist_half_depth_f=0.060,
        hips_half_width_f=0.112, hips_half_depth_f=0.078,
        long_hair=True, sleeves="short",
        colours={
            "skin": _SKIN_LIGHT, "hair": (30, 48, 74),
            # a beige top close to the room's beige wall; dark trousers near the sofa's
            "top": (150, 178, 196), "bottom": (70, 60, 58), "shoes": (40, 40, 44),
        },
    ),
    "man": Subject(
        name="man", stature_m=1.72, girth=1.0,
        knee_f=0.278, upper_arm_f=0.192, forearm_f=0.151,  # longer thighs and arms than the table
        sleeves="short",
        colours={
            "skin": _SKIN_MID, "hair": (32, 36, 40),
            # a green-grey T-shirt, blue jeans close to the rug's blue
            "top": (92, 120, 84), "bottom": (118, 78, 52), "shoes": (200, 200, 205),
        },
    ),
    "broad_man": Subject(
        name="broad_man", stature_m=1.85, girth=1.18,
        shoulder_half_f=0.110, hip_half_f=0.054,
        knee_f=0.281, upper_arm_f=0.181, forearm_f=0.151,  # a short upper arm, a long forearm
        chest_half_width_f=0.096, chest_half_depth_f=0.072,
        waist_half_width_f=0.090, waist_half_depth_f=0.070,
        hips_half_width_f=0.098, hips_half_depth_f=0.068,
        loose_clothing=True, clothing_m=0.028, sleeves="long",
        colours={
            "skin": _SKIN_TAN, "hair": (40, 40, 40),
            # a loose grey shirt close to the grey walls and floor in some views
            "top": (138, 138, 132), "bottom": (64, 82, 98), "shoes": (30, 30, 30),
        },
    ),
}
"""The built-in subjects by name (``woman`` 1.60 m long hair, ``man`` 1.72 m, ``broad_man`` 1.85 m loose clothing)."""

SUBJECT_NAMES: tuple[str, ...] = tuple(SUBJECTS)


def get_subject(name: str | Subject) -> Subject:
    """The subject named ``name`` (or ``name`` itself if it is a :class:`Subject`)."""
    if isinstance(name, Subject):
        return name
    try:
        return SUBJECTS[name]
    except KeyError:
        raise BodypadInputError(
            f"unknown synthetic subject {name!r}", field="subject",
            expected=" | ".join(SUBJECTS), got=repr(name),
        ) from None
