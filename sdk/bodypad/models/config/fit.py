"""Configuration of the body-model fitting stage (METHOD §4–5).

Every threshold of the fitter, in metres, degrees, seconds or voxel counts.
Where the paper is garbled, the ``*_mode`` options pick a reading; the
defaults are the readings that measured best on the synthetic world
(docs/fitting.md gives the numbers).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["FitConfig"]


class FitConfig(StrictModel):
    """Thresholds of the hierarchical fitter (head → torso → shoulders → arms; hips → legs)."""

    min_voxels: int = Field(default=200, ge=1, description="Fewer occupied voxels than this: no player (state 'empty').")
    max_points: int = Field(default=40000, ge=500, description="Hulls with more voxels are fitted on an even subsample of about this many (speed); every voxel is still labelled.")
    fit_voxel_m: float = Field(default=0.02, ge=0, le=0.2,
                               description="Hulls carved finer than this are fitted on a random subsample at about "
                                           "this voxel size's density (a 10 mm hull on one voxel in 8), so the "
                                           "fitter's cost does not grow with the grid; every voxel is still "
                                           "labelled. 0 = every voxel (up to max_points).")
    # --- initialisation (METHOD §4, §5.2–5.3 init) ---
    min_stature_m: float = Field(default=1.0, gt=0, description="Initialise only when the voxel bounding box is at least this tall, metres.")
    stature_to_the_voxel: bool = Field(default=False, description="Beyond the paper: measure the stature from the floor (half a voxel below the lowest voxel centres) to the top of the head found within the top voxel (bodypad.pipeline.fit.init.head_apex), less hair_m; off: from the lowest to the highest voxel centre (the paper's bounding box), which is up to a voxel short by the grid's phase alone. Off by default for now: better on every scripted session and on 5 of 6 BVH runs, but with it the reliability scene's Y-pose after a lighting step is missed (the left forearm folds down onto the head; docs/fitting.md, fourth session).")
    hair_m: float = Field(default=0.012, ge=0, le=0.1, description="Thickness of hair on top of the head, subtracted from the measured top of the head when stature_to_the_voxel is on (stature is to the scalp; the synthetic subjects' hair is 0.007 of the stature, 11-13 mm).")
    max_stature_m: float = Field(default=2.3, gt=0, description="… and at most this tall, metres.")
    init_head_spread_m: float = Field(default=0.16, gt=0, description="Upright-stance test: the top slab's voxels lie within this horizontal distance of their centroid, metres (arms below the head).")
    proportions: Literal["anthropometric", "paper"] = Field(
        default="anthropometric",
        description="Initial lengths as fractions of the stature: the paper's (torso 3/8, arms 1/6, legs 1/4) or the anthropometric table's (Drillis & Contini).")
    learn_frames: int = Field(default=30, ge=1, description="Frames over which learnt dimensions are measured (median) before being held constant.")
    # --- global tracking (§5.1) ---
    cube_iterations: int = Field(default=5, ge=1, description="Mean-shift iterations of the tracking cube per frame.")
    # --- head (§5.2) ---
    head_step_mode: Literal["centroid", "count_ratio", "paper"] = Field(
        default="centroid", description="Reading of the garbled head step d_m (see METHOD §5.2).")
    head_iterations: int = Field(default=5, ge=1, description="Head sphere steps per frame (the paper: 1).")
    head_relocate_mode: Literal["keep_length", "paper"] = Field(
        default="keep_length", description="Reading of the head relocation distance d_rl (METHOD §5.2).")
    head_top_anchor: float = Field(default=0.5, ge=0, description="Beyond the paper: after its sphere steps the head centre is moved along the spine to one head radius below the top of the voxels in a column through it, by at most this many head radii (0 = off).")
    # --- torso (§5.3) ---
    neck_refine: Literal["paper", "across"] = Field(default="across", description="The neck sphere's centroid moves the neck fully ('paper') or only across the spine ('across', beyond the paper: the sphere at the top of the torso is drawn down into the shoulders, so along the spine the neck keeps its learnt distance from the head).")
    torso_axis: Literal["pivot", "line"] = Field(default="line", description="After the paper's axis refinement about the neck ('pivot'), 'line' also moves the axis onto the line through the torso halves' centroids, and the neck with it (beyond the paper: a neck placed from a head that sits ahead of a bending spine otherwise stays off the trunk, and the pelvis goes off the other way).")
    torso_iterations: int = Field(default=6, ge=1, description="Axis refinement iterations of the torso cylinder.")
    torso_elliptic: bool = Field(default=True, description="Label torso voxels with the measured width × depth ellipse (beyond the paper's circle of the mean radius).")
    arms_clear_deg: float = Field(default=50.0, gt=0, lt=180, description="The torso's width and depth are measured only in frames where both upper arms are raised at least this far from hanging, degrees.")
    torso_label_width: float = Field(default=0.85, gt=0.3, le=1.5, description="Torso voxels are those inside this fraction of the measured half-width, so that arms held against the torso keep their voxels.")
    torso_bottom_margin: float = Field(default=0.06, ge=0, le=0.2, description="Torso voxels extend this far below the pelvis (the hips), as a fraction of the stature.")
    orientation_elongation: tuple[float, float] = Field(default=(1.0, 1.0), description="The torso's left-right line fit is trusted not at all when the projected upper slab's elongation (s.d. along / across the line) is at most the first value, fully from the second (linear in between), so a round cross-section does not turn the body.")
    facing_from_arms: bool = Field(default=True, description="At initialisation, when the feet do not tell front from back, arms held out sideways do: they are carried a little in front of the body (beyond the paper).")
    facing_tilt_deg: float = Field(default=15.0, gt=0, lt=90, description="Front/back vote: a spine tilted further than this from the vertical votes for the side it leans to (people bend forward), degrees.")
    facing_head_ahead_m: float = Field(default=0.0, ge=0, description="Front/back vote: a head centre further than this off the spine's line (perpendicular to it) votes for the side it is on (the head sits ahead of the neck), metres; 0 = off (the default: on the trunk's centre line, torso_axis 'line', the head's offset says more about the build than the facing — the scripted man's head is 2–4 cm behind it, the BVH actor's ahead — and the vote turned him round every ~10 s; docs/fitting.md).")
    facing_feet_s: float = Field(default=1.0, ge=0, description="Front/back vote: for this long after the track is (re-)initialised, the feet (their floor voxels ahead of the shins, the initialiser's cue) vote every frame the spine is upright, so that one frame's wrong cue does not start the track turned round (the Pose2Sim demo: 25 frames); seconds, 0 = off.")
    facing_feet_vote: float = Field(default=1.0, ge=0, le=1, description="Front/back vote: the weight of the feet's vote (the spine's is 1).")
    facing_knee_m: float = Field(default=0.1, ge=0, description="Front/back vote: a fitted knee further than this off its hip-foot line votes for the side it bends to (knees bend forward); 0 = off, metres.")
    facing_knee_vote: float = Field(default=0.35, ge=0, le=1, description="Front/back vote: the weight of one knee's vote (the spine's is 1). Decayed by facing_decay, one knee alone reaches at most facing_knee_vote / (1 - facing_decay): 7 at 0.35 (was 0.5: 10), under facing_flip_votes, so a knee fitted behind its leg cannot turn the body round by itself; the spine, or both knees, still can (docs/fitting.md).")
    facing_decay: float = Field(default=0.95, ge=0, lt=1, description="Per-frame decay of the front/back votes.")
    facing_flip_votes: float = Field(default=8.0, gt=0, description="When the decayed votes say 'backwards' by this much, left and right are swapped (the body is turned round).")
    lateral_from: Literal["line", "tangents"] = Field(default="tangents", description="The torso's left-right direction: the least-squares line through its upper slab's voxels (the paper), or ('tangents', beyond it; when the tracker knows the cameras) the ellipse tangent to each camera's outermost rays past the slab: a 4-view hull's section is a polygon whose line turns 6-11° towards its corners (docs/fitting.md).")
    lateral_tangent_max_deg: float = Field(default=10.0, gt=0, le=90, description="The tangents' direction is used only within this angle of the line's (a trunk bent forward breaks its assumption, a prism along the spine; the woman's hair and a disturbed segmentation turned it 10-20 degrees), degrees.")
    lateral_tangent_bias_s: float = Field(default=10.0, ge=0, description="Beyond the first gate: the line's turn from the tangents (the hull's polygon turns the line by as much every frame while the player faces one way: the broad man's loose shirt 9-13 degrees, past the gate, so the line was used all session) is learnt as a running mean with this time constant, seconds, and tangents that far from the line are used while within lateral_tangent_bias_band_deg of that learnt turn; a sudden turn of the tangents alone (hair, a disturbed segmentation, arms in the slab) is still refused; 0 = off (the gate about the line alone).")
    lateral_tangent_bias_band_deg: float = Field(default=4.0, gt=0, le=45, description="Tangents past lateral_tangent_max_deg from the line are used where they are within this of the line turned by its learnt turn (lateral_tangent_bias_s), degrees: wide enough for a steady turn's frame-to-frame spread, narrow enough to refuse a Y-pose's (the woman's tangents turn 6 degrees further as her arms go up, and her arm then reads otherwise).")
    lateral_tangent_turn_max_deg: float = Field(default=20.0, gt=0, le=90, description="Tangents further than this from the line's direction are never used nor learnt from (a trunk bent forward turns them further), degrees.")
    lateral_tangent_top: float = Field(default=0.1, ge=0, lt=0.5, description="The tangents use the upper slab's voxels from this fraction of the torso length below the neck (0.1: the line's whole slab; a higher value keeps arms held out sideways, whose ends the slab's gate cuts, out of it, but measured worse: docs/fitting.md).")
    lateral_without_forearms: float = Field(default=2.5, ge=0, le=5, description="Beyond the paper: the torso's left-right line is fitted without the voxels within this many forearm radii of last frame's forearms and hands, and so are the tangents (arms folded in front of the chest turned it), 0 = off.")
    orientation_smoothing: float = Field(default=0.5, ge=0, lt=1, description="Weight of the previous frame in the torso's left-right direction.")
    orientation_predict: bool = Field(default=False, description="Beyond the paper (off by default: with it and stature_to_the_voxel on, the reliability scenario of a lighting step misses its yes; docs/fitting.md): the torso's left-right direction is compared with (sign continuity) and smoothed towards last frame's turned on at its own yaw rate, not last frame's as it was: a fast turn (the BVH walk: 95 degrees in a second) otherwise leaves it more than 90 degrees behind and the sign test keeps it the wrong way round.")
    orientation_max_rate: float = Field(default=6.0, gt=0, description="The yaw rate orientation_predict uses is held within this, rad/s.")
    # --- shoulders (§5.4) ---
    shoulder_kmeans_weight: float = Field(default=0.0, ge=0, le=1, description="Weight of the k-means shoulder estimate against the rigid one from the torso frame.")
    shoulder_max_jump_m: float = Field(default=0.08, gt=0, description="A shoulder moving further than this in one frame is a jump, handled as shoulder_jump says, metres.")
    shoulder_jump: Literal["hold", "clamp"] = Field(default="clamp", description="A shoulder that moved further than shoulder_max_jump_m in one frame: 'clamp' moves at most that far towards its new place; 'hold' takes the neck's displacement instead (the paper's rule; on the rigid shoulders of a torso that turned fast it never lets them come back: docs/fitting.md).")
    shoulder_min_separation_m: float = Field(default=0.2, gt=0, description="Shoulders closer than this are pushed apart, metres.")
    outer_cylinder_margin_m: float = Field(default=0.12, gt=0, description="The outer cylinder's radius exceeds the torso's by this, metres.")
    kmeans_min_voxels: int = Field(default=15, ge=1, description="Fewest voxels per arm cluster for the k-means step to count.")
    # --- limbs (§5.4) ---
    limb_mode: Literal["tracked", "paper", "best"] = Field(
        default="tracked", description="Where the first sphere of each limb segment goes: along last frame's direction ('tracked'), the paper's fixed placement, or both and more ('best': tracked, paper and towards the farthest voxel, the chain holding most of the limb's voxels kept).")
    sphere_margin: float = Field(default=1.3, gt=0.5, le=3, description="Tracked spheres' radius, in half segment lengths.")
    limb_retry_support: float = Field(default=0.6, ge=0, le=5, description="A tracked limb whose segments hold fewer voxels than this fraction of their cylinders' volume is searched again the paper's way on its side of the body.")
    limb_reach_retry: float = Field(default=0.25, ge=0, le=2, description="Beyond the paper: when a limb's voxels reach further from its root than its fitted end by more than this fraction of the limb's length, the limb is fitted again straightened towards its farthest voxel and the chain holding more voxels is kept (0 = off).")
    arm_flank_retry: float = Field(default=0.0, ge=0, le=5, description="Beyond the paper: an arm whose elbow lies in the torso's flank while more than this fraction of an upper arm's volume of its voxels off the body (outside the torso's measured section grown by the arm's radius) is left unexplained is searched again on those voxels alone, and its return is not held back as a jump (a broad or leaning trunk, an arm held out: the Pose2Sim demo; docs/fitting.md); 0 = off (the default: on the synthetic BVH motions it fires on phantom volume and adds frames far off). 0.5 measured.")
    arm_flank_retry_margin: float = Field(default=0.2, ge=0, le=5, description="The flank retry replaces the fitted arm only when it explains more off-body voxels by this fraction.")
    phantom_cover: bool = Field(default=False, description="Beyond the paper: before each tracked frame's fit, drop the hull's phantom volume — the voxels its silhouettes do not need, given the previous frame's skeleton (bodypad.pipeline.fit.cover; needs the cameras). docs/fitting.md, 2026-12-24.")
    phantom_cover_cell: float = Field(default=0.5, gt=0, le=4, description="The phantom cover's image cells, as a fraction of a voxel's mean projected side.")
    phantom_cover_grow: int = Field(default=1, ge=0, le=4, description="The phantom cover keeps every hull voxel within this many voxels of the needed core.")
    phantom_cover_near_m: float = Field(default=-1.0, ge=-1, le=1, description="The phantom cover also keeps every hull voxel within this distance of the previous frame's body (its parts' surfaces; -1 = none).")
    limb_reach_retry_margin: float = Field(default=0.05, ge=0, le=1, description="The straightened chain of the reach retry replaces the fitted one only when it holds more voxels, by more than this fraction times how far its end moves in limb lengths (one that goes elsewhere needs clearly more support: the woman's Y-pose phantom, docs/fitting.md); 0 = whenever it holds more.")
    knee_recentre: float = Field(default=2.0, ge=0, le=3, description="Beyond the paper: each knee is re-centred on the voxels in a sphere of this many thigh radii around it (bone length held), 0 = off.")
    elbow_recentre: float = Field(default=1.5, ge=0, le=3, description="The same for the elbows, in upper-arm radii, 0 = off.")
    end_from_extremity: bool = Field(default=False, description="Place hands and feet from the limb's extremity (fingertips, sole) less the hand length / ankle height, then the middle joint by two-bone IK (beyond the paper).")
    end_recentre: tuple[Literal["arm", "leg"], ...] = Field(
        default=("arm", "leg"),
        description="Beyond the paper: the hands (arm) and feet (leg) moved, perpendicular to the lower bone and its length "
                    "held, onto the centroid of their limb's voxels in the section just before them (the wrist, the ankle; "
                    "limbs.slab_offset): the sphere steps' centroid of the whole forearm or shank is pulled off the bone by "
                    "the hull's phantom volume behind a calf or beside a forearm (docs/fitting.md). Empty: off.")
    end_recentre_along: float = Field(default=1.0, gt=0, le=6, description="Length of end_recentre's section along the bone, in lower-limb radii (0.75-1.0 measured best; 0.5 and 1.5 lose the gain on a leg).")
    limb_outer_edge: bool = Field(default=True, description="Beyond the paper: move each elbow, hand, knee and foot outwards (the body's lateral axis, perpendicular to its bone) so that the outer edge of its limb's voxels lies one joint radius (JOINT_GIRTH × stature) from it, bone lengths held: the 4-camera hull's phantom volume between the legs and beside the torso pulls the sphere steps' centroids inwards.")
    limb_outer_edge_inward_m: float = Field(default=0.04, ge=0, le=0.2, description="The outer-edge placement moves a joint inwards by at most this, metres (a hull narrower outside than the joint's radius: the broad man's hanging sleeves, whose free voxels lie outside the torso; 0.02 left his elbows 36 mm out, 0.04 and 0.06 19 mm).")
    limb_outer_edge_outward_m: float = Field(default=0.05, ge=0, le=0.2, description="… and outwards by at most this, metres (a hull wider outside than the body too: loose clothes, a polygon's corner).")
    limb_girth_from_data: bool = Field(default=True, description="Beyond the paper: the joint radii the outer-edge placement uses are measured from the voxels — half the width of the limb across its bone, in the outward direction, while the joint is clear of the torso, the head and the other limbs — the median of the first learn_frames such measurements, pooled over left and right, held within 0.8-2.5 × JOINT_GIRTH × stature (sleeves, loose trousers and the hull's own widening make a limb wider than the anthropometric table); off: JOINT_GIRTH × stature.")
    max_joint_speed_m_s: float = Field(default=6.0, gt=0, description="A joint moving faster than this is an impossible jump: the previous displacement is applied instead, m/s.")
    jump_release_support: float = Field(default=0.25, ge=0, le=2, description="A limb joint's impossible jump is held back only while its previous direction keeps at least this fraction of the segment's expected voxels along it (beyond the paper: otherwise a hand once misplaced in empty space never returns); 0 = always held back.")
    jump_hold_s: float = Field(default=0.2, ge=0, description="A limb joint's jump is held back for at most this long in a row (as many frames as make it); then the fitted position is taken: a limb whose held place lies along other voxels (a forearm folded onto its upper arm) otherwise never comes back. Seconds, 0 = no limit.")
    max_elbow_flexion_deg: float = Field(default=150.0, gt=0, le=180, description="Joint limit of elbow and knee flexion, degrees: a limb folded further is searched again.")
    kernels: Literal["auto", "numpy", "compiled"] = Field(default="auto", description="How the fitter's per-voxel loops (limb and torso steps) run: 'numpy' (the definition), 'compiled' (the same loops compiled by numba, the same results to the bit, ~3 ms a frame less; an error when numba cannot be imported), or 'auto' (compiled when numba imports, numpy otherwise, with a warning).")
    # --- track state ---
    recheck_every: int = Field(default=5, ge=1, description="Every this many frames the upright-stance initialiser is run beside the track…")
    recheck_distance_m: float = Field(default=0.12, gt=0, description="… and when its head is further than this from the tracked head, the track is re-initialised, metres.")
    lost_after_frames: int = Field(default=3, ge=1, description="Frames of failed validation before the track is declared lost and re-initialised.")
    min_torso_fill: float = Field(default=0.35, gt=0, le=1, description="Torso cylinder must be at least this full of voxels to count as tracked.")

    @classmethod
    def for_recording(cls) -> "FitConfig":
        """The fit ``bodypad track`` starts from: the phantom cover (keeping the previous body's volume) and the
        flank retry on. A recording's rig may see the player from fewer real directions than a ring of cameras
        (the Pose2Sim demo's four face each other in pairs: a third of its hull is phantom); on that demo the
        pair measures 0.361 → 0.100 m (MediaPipe masks), 0.498 → 0.433 m (clip_mode) and 387 → 112 mm on its
        perfect silhouettes
        (docs/fitting.md, *2026-12-24*). With the cover the voxels kept are those the last skeleton explains, so a
        body turned round by a fast turn is turned back only by the front/back votes, which in a walk hover just
        short of the default threshold: ``facing_flip_votes`` is 6 here (the synthetic woman's walk 105.6 → 50.8 mm,
        the Pose2Sim demo 100 → 98 mm; docs/fitting.md, *2026-12-24, third session*). The live pad keeps all three
        off: on the synthetic ring's BVH motions the cover still turns some tracks round, and it costs more than
        the rest of the fit (docs/fitting.md)."""
        return cls(phantom_cover=True, phantom_cover_near_m=0.0, arm_flank_retry=0.5, facing_flip_votes=6.0)
