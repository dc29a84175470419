"""Configuration of the silhouette stage (METHOD §2).

Every threshold of background subtraction, shadow removal, cleanup and region
merging lives here, with its unit. Pixel sizes are given for a 640×480 view
and (except ``grow_px``) scale with the image (``*_px`` lengths by ``width / 640``, ``*_px2``
areas by its square), so the same config works on 1080×1920 video.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from bodypad.models.base import StrictModel

__all__ = ["SegmentConfig", "ShadowConfig", "RegionConfig", "ClipBackgroundConfig", "RoiConfig"]


class ShadowConfig(StrictModel):
    """The paper's shadow test: a shadow keeps the background's chromaticity at lower brightness.

    A foreground candidate pixel I is a shadow of background B when its
    brightness ratio ``a = (I·B) / (B·B)`` lies in ``[min_ratio, max_ratio]``
    and its chromaticity distortion ``|I − a·B| / |B|`` is below
    ``max_chroma``.
    """

    enabled: bool = Field(default=True, description="Remove shadow pixels from the foreground.")
    min_ratio: float = Field(default=0.4, ge=0.0, le=1.0,
                             description="Darkest shadow: brightness ratio I/B at least this (deeper = real object).")
    max_ratio: float = Field(default=0.97, ge=0.0, le=1.2,
                             description="Lightest shadow: brightness ratio I/B at most this.")
    max_chroma: float = Field(default=0.04, ge=0.0, le=1.0,
                              description="Largest chromaticity distortion |I − aB| / |B| a shadow may have.")
    min_background: float = Field(default=20.0, ge=0.0, le=255.0,
                                  description="Background darker than this (|B| / √3, grey levels) is never shadow-tested.")
    cross_view: bool = Field(default=True,
                             description="Give back pixels the shadow test removed where the other views see "
                                         "body along their ray (a dark limb over a bright floor has a shadow's "
                                         "colour; a shadow on the floor has nothing behind it in the other views).")
    cross_view_band_px: float = Field(default=4.0, ge=0, le=50,
                                      description="Only shadow-removed pixels within this distance of the mask are "
                                                  "checked, px (at 640×480; scales with the image).")
    cross_view_min_views: int = Field(default=2, ge=1, le=100,
                                      description="A pixel is given back only when at least this many other views "
                                                  "see foreground at a point on its ray that every other view seeing "
                                                  "it calls foreground.")
    cross_view_max_ratio: float = Field(default=0.9, ge=0.0, le=1.2,
                                        description="Only pixels whose own colour (before the pre-blur) has a "
                                                    "brightness ratio to the background of at most this are checked "
                                                    "(the blur darkens a background rim round a dark body).")
    cross_view_min_height_m: float = Field(default=0.4, ge=0.0, le=3.0,
                                           description="…and only at points at least this high above the floor, m "
                                                       "(world z): a floor shadow's ray meets the other views' hull "
                                                       "round the feet, low down.")


class RegionConfig(StrictModel):
    """Cleanup (morphology) and the paper's region merging."""

    open_px: int = Field(default=0, ge=0, le=15,
                         description="Morphological opening kernel (ellipse diameter, px); 0 = none. Removes speckle.")
    close_px: int = Field(default=5, ge=0, le=25,
                          description="Morphological closing kernel (ellipse diameter, px); 0 = none. Bridges cracks.")
    min_area_px2: float = Field(default=40.0, ge=0,
                                description="Regions smaller than this are dropped before merging, px².")
    seed_min_area_px2: float = Field(default=600.0, ge=0,
                                     description="No player when the largest region is smaller than this, px².")
    overlap_frac: float = Field(default=0.2, ge=0, le=1,
                                description="A region merges when its x-range overlaps the player's by at least "
                                            "this fraction of its own width.")
    max_x_gap_px: float = Field(default=30.0, ge=0,
                                description="A region merges when its x-range is within this distance of the player's, px.")
    max_y_gap_px: float = Field(default=30.0, ge=0,
                                description="…and its y-range within this distance of the player's (above or beside), px.")
    max_gap_below_px: float = Field(default=8.0, ge=0,
                                    description="A region below the player's box merges only within this distance, px "
                                                "(nothing of an upright player lies below the feet: floor glare, reflections).")
    max_merged_area_frac: float = Field(default=2.0, gt=0,
                                        description="Stop merging when the summed area would exceed this multiple "
                                                    "of the seed region's area.")
    fill_holes_px2: float = Field(default=150.0, ge=0,
                                  description="Enclosed background holes smaller than this are filled, px² "
                                              "(bigger ones, e.g. between arm and torso, are real).")
    grow_px: float = Field(default=-1.0, ge=-3, le=25,
                           description="Grow (> 0) or shrink (< 0) the final mask by this many pixels of the working "
                                       "image (not scaled with its size): shrinking by "
                                       "one pixel removes the mixed-colour rim an antialiased edge leaves outside "
                                       "the body; growing gives carving a margin for calibration error.")


class ClipBackgroundConfig(StrictModel):
    """Background estimated from the clip itself, for recordings without a clean plate."""

    frames: int = Field(default=24, ge=5, le=1000,
                        description="Frames sampled (evenly over the clip or the first frames seen) to estimate the background.")
    scale: float = Field(default=0.65, gt=0.05, le=1.0,
                         description="Estimate the background at this fraction of the working size (speed).")
    mode_tolerance: float = Field(default=12.0, gt=0, le=100,
                                  description="Two samples of a pixel agree when every channel differs by at most this, "
                                              "grey levels; the background is the colour most samples agree with.")
    support: float = Field(default=0.8, gt=0, le=1,
                           description="A pixel whose densest mode holds fewer than this fraction of the samples "
                                       "was visited by something moving.")
    close_px: int = Field(default=13, ge=0, le=51,
                          description="Closing of the clip-mode candidates (ellipse diameter, px at 640×480): the "
                                      "player matches an imperfect background in patches.")
    fill_holes_px2: float = Field(default=7000.0, ge=0,
                                  description="Holes the clip-mode candidates enclose up to this size are filled, px² at 640×480.")
    threshold: float = Field(default=20.0, gt=0, le=255,
                             description="A pixel is foreground when its colour differs from the background by more "
                                         "than this (largest channel difference, grey levels).")


class RoiConfig(StrictModel):
    """Work only where the player is: a region of interest around the last mask (or a given box).

    Used with extractors that can work on part of the frame (``mog2``: a grid
    of per-tile models). Inside the region the masks are those of the
    whole-frame path; the whole frame is used while learning, after a
    lighting change, every ``full_every`` frames, when no player is known
    and when the mask comes within ``edge_px`` of the region's border.
    """

    enabled: bool = Field(default=True, description="Use the region of interest (False: always the whole frame).")
    tile_px: int = Field(default=32, ge=8, le=640,
                         description="Side of the background model's square tiles, px of the working image; "
                                     "regions are rounded out to whole tiles.")
    pad_px: float = Field(default=24.0, ge=0,
                          description="Tiles within this distance of the last mask (a square around each pixel) are worked on, px "
                                      "(covers a frame's movement).")
    edge_px: float = Field(default=8.0, ge=0,
                           description="A mask closer than this to the region's border (not the image's) is "
                                       "redone on the whole frame, px.")
    full_every: int = Field(default=25, ge=1,
                            description="Re-acquire on the whole frame at least every this many frames "
                                        "(cameras staggered).")
    max_frac: float = Field(default=0.6, gt=0, le=1,
                            description="A region larger than this fraction of the frame is not worth it: "
                                        "the whole frame is used.")


class SegmentConfig(StrictModel):
    """Silhouettes: background subtraction, shadow removal, cleanup and region merging."""

    method: str = Field(default="mog2", description="Foreground extractor name (a registered plugin): "
                                                    "'mog2' (clean plate: learns the empty scene) or "
                                                    "'clip_mode' (no clean plate: background from the clip).")
    max_work_pixels: int = Field(default=640 * 480, ge=64 * 48,
                                 description="Larger images are processed downscaled to at most this many pixels "
                                             "(masks are returned at the image's own size).")
    model_scale: float = Field(default=1.0, gt=0.1, le=1.0,
                               description="Run the background model at this fraction of the image size; the mask "
                                           "is upsampled back (speed against boundary accuracy).")
    blur_px: int = Field(default=3, ge=0, le=15,
                         description="Gaussian pre-blur kernel (odd, px; 0/1 = none) against sensor noise, "
                                     "so the per-pixel test can be tighter.")
    kernels: Literal["auto", "opencv", "compiled"] = Field(
        default="auto",
        description="How the segmenter's per-pixel loops run (the 'mog2' models and the shadow test): 'opencv' "
                    "(OpenCV's calls: cv2.BackgroundSubtractorMOG2 per tile, whole-plane arithmetic), 'compiled' "
                    "(the same algorithms compiled by numba, one pass over the pixels that need it: the same masks "
                    "to the bit; MOG2's detection at rate 0 reads the model without OpenCV's no-op weight "
                    "renormalisation; an error when numba cannot be imported), or 'auto' (compiled when numba "
                    "imports, OpenCV's otherwise).")
    history: int = Field(default=500, ge=10, description="MOG2 history, frames.")
    mixtures: int = Field(default=3, ge=1, le=8,
                          description="MOG2 Gaussians per pixel (OpenCV's default is 5; 3 gave the same masks on "
                                      "the synthetic world and costs about 20 % less).")
    var_threshold: float = Field(default=6.0, gt=0, description="MOG2 squared Mahalanobis distance threshold.")
    var_min: float = Field(default=4.0, gt=0, le=75,
                           description="MOG2 variance floor (setVarMin; OpenCV's default is 4): the smallest "
                                       "variance a pixel's Gaussian may shrink to, in squared intensity levels.")
    learn_rate: float = Field(default=0.02, ge=0, le=1,
                              description="Learning rate while the scene is empty (initial phase), per frame.")
    adapt_rate: float = Field(default=0.0005, ge=0, le=1,
                              description="Learning rate once a player is seen: slow, so a still player is not absorbed.")
    update_every: int = Field(default=16, ge=1, le=100,
                              description="After the learning phase, each pixel's model is updated every this many "
                                          "frames (at adapt_rate × this), from the frame with the player masked out "
                                          "(tiled models: one band of tile rows per frame); "
                                          "1 = plain MOG2 updating on every whole frame.")
    protect_px: float = Field(default=15.0, ge=0,
                              description="Pixels within this distance of the last player mask are not learnt "
                                          "(and not used to measure the gain), px.")
    hidden_noise: bool = Field(default=True,
                               description="Teach the pixels hidden by the player (within protect_px) the background "
                                           "plus noise of the scale measured on the band's visible background, "
                                           "not the bare background (whose lack of noise shrinks their variance "
                                           "over minutes until the flicker there turns foreground).")
    hidden_sample: int = Field(default=1000, ge=50, le=1_000_000,
                               description="Visible pixels of a band (this many to twice as many) the hidden pixels' "
                                           "brightness ratio and noise scale are estimated on (medians).")
    learn_frames: int = Field(default=25, ge=0,
                              description="Frames learnt at learn_rate before switching to adapt_rate.")
    gain_compensation: bool = Field(default=True,
                                    description="Divide each frame by the per-channel brightness gain measured on "
                                                "the background (a global lighting change then costs nothing).")
    gain_tolerance: float = Field(default=0.03, ge=0, le=1,
                                  description="Gains within this of 1 are left alone.")
    background_refresh: int = Field(default=8, ge=1,
                                    description="Re-read the background estimate (for shadows and gain) every this many "
                                                "frames; with a tiled model each band is re-read when it is taught "
                                                "(every update_every frames).")
    relight_fraction: float = Field(default=0.5, gt=0, le=1,
                                    description="A view whose foreground covers more than this fraction of the frame "
                                                "is taken as a lighting change: its model relearns quickly.")
    relight_frames: int = Field(default=8, ge=1, description="Frames of fast relearning after a lighting change.")
    relight_rate: float = Field(default=0.25, gt=0, le=1, description="Learning rate while relearning after a lighting change.")
    shadow: ShadowConfig = Field(default_factory=ShadowConfig)
    regions: RegionConfig = Field(default_factory=RegionConfig)
    clip: ClipBackgroundConfig = Field(default_factory=ClipBackgroundConfig)
    roi: RoiConfig = Field(default_factory=RoiConfig)
    threads: int = Field(default=0, ge=0, le=64,
                         description="cv2 threads for this stage; 0 = leave OpenCV's setting alone.")
    processes: int = Field(default=-1, ge=-1, le=64,
                           description="Segment in this many worker processes (camera c in worker c % processes; "
                                       "the same masks, and no GIL shared with the fitter); 0 = in the pad's own "
                                       "process (on its threads); -1 = auto: one per core, at most 2, none on one "
                                       "core. Worker processes load extractors from installed plugins only.")

    @classmethod
    def for_recording(cls) -> "SegmentConfig":
        """The settings for a recording with no clean background plate (``bodypad track``).

        ``clip_mode`` (background from the clip: call ``Segmenter.prime`` with
        frames sampled over the recording) and no rim erosion (its masks are
        made at a reduced working size, where the rim is sub-pixel).
        """
        return cls(method="clip_mode", regions=RegionConfig(grow_px=0.0))
