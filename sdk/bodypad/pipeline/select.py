"""Which voxels are the player: hull-level selection before the fitter (issue 11).

The fitter models one body. Two things in a hull break that model, and
:class:`PlayerSelector` keeps them away from it:

- **a body cut by the edge of the play volume** — a player walking in (or
  standing half outside) carves as a slice. Initialising on that slice gives a
  body model whose limbs are wrong for the rest of the track (the re-entry
  defect: the right arm read "up" for minutes while it hung down). So a
  player who is *not tracked* is acquired only once their voxels no longer
  lie on the volume's side walls (at most ``EDGE_FRACTION`` of them, a hand
  reaching out); until then the state is ``"lost"`` (someone is there, not
  tracked). A tracked player who reaches or steps partly out stays tracked.
- **two people** — the hull is split into connected components on the floor
  plan (8-connected columns of the voxel grid); components of at least
  ``PERSON_FRACTION`` of the largest one (and the fitter's ``min_voxels``) are
  people, smaller ones are carving debris and stay with the hull. With two or
  more people the player is the one whose footprint holds (or is nearest)
  the tracked pelvis; with nobody tracked, the one nearest the centre of the
  volume, unless two are within ``AMBIGUOUS_M`` of the same distance: then
  the state is ``"ambiguous"`` and nothing is fitted. A player component
  ``MERGE_GROWTH`` times the player's usual size (learnt while tracked, per
  number of carving views, forgotten when the scene has been empty for
  ``FORGET_EMPTY_SETS`` frame sets) is ``"ambiguous"`` too — someone walked
  into the player and their hulls merged, or the two people's hulls made
  ghost volumes between them — and the track and the fitter's body model are
  dropped (``tracker.reset()``), so it restarts cleanly (nearest the centre,
  body inside the volume) once they are apart. "Apart" has hysteresis: a
  player who is not tracked is acquired only when their component is within
  ``REACQUIRE_GROWTH`` of the usual size (while it is larger the state stays
  ``"ambiguous"``). As the other person walks away the hulls separate into
  components before the ghost volumes between them are gone: the player's
  component is still ~1.7× its usual size, and a body model initialised on it
  gets a leg from the ghost for the rest of the track (measured, scenario
  ``intruder``: right foot 1.3 m off, the Y-pose never read).

``"ambiguous"`` is not tracked: no skeleton, no pose, no commands (CONVENTIONS
§3's tracking states; docs/troubleshooting.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
# at import, not in the first frame that has voxels: importing scipy.ndimage takes ~0.5 s, a stall on the
# processing thread just as the player walks in (tests/device/test_no_import_in_a_frame.py)
from scipy import ndimage

from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.types import FitResult, Hull

__all__ = ["PlayerSelector", "Selection", "EDGE_FRACTION", "PERSON_FRACTION", "AMBIGUOUS_M",
           "MERGE_GROWTH", "REACQUIRE_GROWTH", "FORGET_EMPTY_SETS"]

EDGE_FRACTION = 0.02
"""A player not yet tracked is acquired only when at most this fraction of their voxels touch the side walls."""
PERSON_FRACTION = 0.3
"""A hull component is a person when it has at least this fraction of the largest component's voxels."""
AMBIGUOUS_M = 0.3
"""With nobody tracked, two people whose distances to the centre differ by less than this are ambiguous, metres."""
MERGE_GROWTH = 1.7
"""While tracked, the player's component growing to this many times its usual size (same views) is ambiguous."""
REACQUIRE_GROWTH = 1.25
"""Not tracked, the player's component is acquired only below this many times its usual size (same views)."""

FORGET_EMPTY_SETS = 10
"""The player's usual size is forgotten after this many frame sets with an empty hull (a new player may come)."""

_SIZE_EMA = 0.1


@dataclass
class Selection:
    """What :meth:`PlayerSelector.select` decided for one hull.

    ``keep`` (M,) bool: the voxels handed to the fitter (``None``: all);
    ``state``: ``None`` (fit normally), ``"lost"`` (a body cut by the volume's
    edge, not yet acquired) or ``"ambiguous"``; ``people``: person-sized
    components seen; ``edge_fraction``: of the kept voxels on the side walls.
    """

    keep: np.ndarray | None
    state: str | None
    people: int
    edge_fraction: float


class PlayerSelector:
    """Chooses the player's voxels in each hull (see the module doc). One per pipeline; plain state."""

    def __init__(self, grid: VoxelGridSpec, *, min_voxels: int = 200) -> None:
        self.grid = grid
        self.min_voxels = int(min_voxels)
        self.shape = grid.shape
        self.tracked = False
        self.anchor: np.ndarray | None = None  # (2,) grid cell (float) of the tracked pelvis
        self.sizes: dict[int, float] = {}  # number of carving views → usual voxel count of the player
        self.empty_run = 0
        self.last = Selection(None, None, 0, 0.0)
        self._size_now: float | None = None

    def reset(self) -> None:
        self.tracked, self.anchor, self.sizes, self.empty_run = False, None, {}, 0

    # ------------------------------------------------------------------ selection
    def _components(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, int]:
        """Component label (1…n) of each voxel's floor cell (i, j), 8-connected, and n."""
        sx, sy = self.shape[0], self.shape[1]
        cell = i * sy + j  # flat cell index: one fancy index instead of two
        occ = np.zeros(sx * sy, bool)
        occ[cell] = True
        lab, n = ndimage.label(occ.reshape(sx, sy), structure=np.ones((3, 3), bool))
        return lab.reshape(-1).take(cell), int(n)

    def _edge(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        sx, sy = self.shape[0], self.shape[1]
        return (i == 0) | (i == sx - 1) | (j == 0) | (j == sy - 1)

    def select(self, hull: Hull) -> Selection:
        m = len(hull)
        self._size_now = None
        if m < self.min_voxels:
            self.empty_run += 1
            if self.empty_run >= FORGET_EMPTY_SETS:
                self.sizes = {}
            self.last = Selection(None, None, 0, 0.0)
            return self.last
        self.empty_run = 0
        idx = np.asarray(hull.indices)
        i, j = idx[:, 0].astype(np.intp), idx[:, 1].astype(np.intp)  # a column at a time: (M, 2) copies are slow
        comp, n = self._components(i, j)
        sizes = np.bincount(comp, minlength=n + 1)
        sizes[0] = 0
        big = max(int(sizes.max()), 1)
        people = [k for k in range(1, n + 1) if sizes[k] >= max(self.min_voxels, PERSON_FRACTION * big)]
        keep: np.ndarray | None = None
        chosen = people[0] if people else int(np.argmax(sizes))
        if len(people) > 1:
            ij = np.stack([i, j], axis=1)
            cells = {k: ij[comp == k].mean(axis=0) for k in people}
            if self.tracked and self.anchor is not None:
                a = np.clip(np.round(self.anchor).astype(int), 0, [self.shape[0] - 1, self.shape[1] - 1])
                hit = [k for k in people if np.any((ij[comp == k] == a).all(axis=1))]
                chosen = hit[0] if hit else min(people, key=lambda k: float(np.linalg.norm(cells[k] - self.anchor)))
            else:
                centre = (np.asarray(self.shape[:2], float) - 1) / 2
                d = sorted((float(np.linalg.norm(cells[k] - centre)) * self.grid.voxel_m, k) for k in people)
                if d[1][0] - d[0][0] < AMBIGUOUS_M:
                    self.last = Selection(np.zeros(m, bool), "ambiguous", len(people), 0.0)
                    return self.last
                chosen = d[0][1]
            # the other people go; carving debris (small components) stays with the player
            others = np.isin(comp, [k for k in people if k != chosen])
            keep = ~others
        mine = comp == chosen
        state: str | None = None
        size = float(sizes[chosen])
        usual = self.sizes.get(int(hull.n_views))
        if usual is not None and size > (MERGE_GROWTH if self.tracked else REACQUIRE_GROWTH) * usual:
            state = "ambiguous"
        n_mine = int(np.count_nonzero(mine))  # the mean of the edge test over the player's voxels, as a count
        edge = float(np.count_nonzero(self._edge(i, j) & mine)) / n_mine if n_mine else 0.0
        if state is None and not self.tracked and edge > EDGE_FRACTION:
            state = "lost"
        self.last = Selection(keep if state is None else np.zeros(m, bool), state, len(people), edge)
        if state is None and len(people) <= 1:
            self._size_now = size
        return self.last

    def observe(self, fit: FitResult, hull: Hull, grid_cell_of_pelvis: np.ndarray | None) -> None:
        """After the fit: remember whether (and where) the player is tracked, and their usual size."""
        self.tracked = bool(fit.tracked)
        if not self.tracked:
            self.anchor = None
            return
        self.anchor = grid_cell_of_pelvis
        s = self._size_now
        if s is None:
            return
        v = int(hull.n_views)
        self.sizes[v] = s if v not in self.sizes else self.sizes[v] + _SIZE_EMA * (s - self.sizes[v])

    # ------------------------------------------------------------------ with a tracker
    def track(self, tracker, hull: Hull, t: float) -> FitResult:
        """Select, fit the kept voxels with ``tracker`` (``update(hull, t) -> FitResult``), remember.

        The result's ``labels`` cover every voxel of ``hull`` (-1 for voxels not handed to the fitter).
        """
        sel = self.select(hull)
        sub = hull if sel.keep is None else _subset(hull, sel.keep)
        if sel.state == "ambiguous":
            # forget the body model too: what it learnt while two people shared the hull is not the player
            # (measured: kept, the re-acquired track lost the player's next Y-pose for its whole hold)
            tracker.reset()
        fit = tracker.update(sub, t)
        if sel.state is not None:  # the tracker saw an empty hull and dropped its track; say why
            fit = FitResult(False, fit.joints, np.zeros_like(np.asarray(fit.confidence, float)),
                            np.full(len(hull), -1, np.int8), sel.state)
        elif sel.keep is not None and fit.labels is not None:
            labels = np.full(len(hull), -1, np.int8)
            labels[sel.keep] = fit.labels
            fit.labels = labels
        pelvis = None
        if fit.tracked:
            from bodypad.models.skeleton import JOINT_INDEX

            p = np.asarray(fit.joints)[JOINT_INDEX["pelvis"], :2]
            pelvis = (p - np.asarray(self.grid.lo[:2])) / self.grid.voxel_m - 0.5
        self.observe(fit, hull, pelvis)
        return fit


def _subset(hull: Hull, keep: np.ndarray) -> Hull:
    return Hull(indices=hull.indices[keep], centres=hull.centres[keep], views=hull.views[keep],
                n_views=hull.n_views, voxel_m=hull.voxel_m)
