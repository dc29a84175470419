"""Which carving path to run this frame: the one predicted faster from measured times (docs/carving.md)."""

from __future__ import annotations

from collections import deque

__all__ = ["PathChooser"]


class PathChooser:
    """Predicts each path's time from what it cost before and picks the cheaper.

    Work units (the carver reports them after each frame):

    - incremental: vote updates (changed pixels × voxels on their LUT lists)
      + hull size; before running it is estimated as changed pixels × the
      measured voxels per changed pixel + hull size;
    - full: voxels voted exactly by the last full run + hull size.

    Each path's rate (ms per work unit) is an exponential moving average of
    its measured frames. Two extra rules keep the rates honest:

    - *refresh*: a path not run for ``refresh`` frames runs once if it is
      predicted at most 3× slower;
    - *still scene*: while the full path wins, the incremental state falls
      behind (its XOR is against older masks). If the number of changed
      pixels against that state stays constant for ``still_frames`` frames,
      the scene is not moving: one incremental frame catches up, after which
      the incremental path costs only what really changes.
    """

    def __init__(self, *, alpha: float = 0.2, refresh: int = 50, still_frames: int = 5,
                 still_frac: float = 0.02) -> None:
        self.alpha = alpha
        self.refresh = refresh
        self.still_frac = still_frac
        self.rate: dict[str, float | None] = {"incremental": None, "full": None}
        self.per_pixel: float | None = None
        self.last_run = {"incremental": -(10**9), "full": -(10**9)}
        self._history: deque[int] = deque(maxlen=still_frames)

    def predict(self, *, changed_pixels: int, hull_size: int, full_voted: int,
                mean_list: float) -> dict[str, float | None]:
        """Predicted ms per path (None = never measured)."""
        r_full = self.rate["full"]
        r_inc = self.rate["incremental"] if self.rate["incremental"] is not None else r_full
        vpp = self.per_pixel if self.per_pixel is not None else mean_list
        return {
            "incremental": None if r_inc is None else r_inc * (changed_pixels * vpp + hull_size),
            "full": None if r_full is None else r_full * (full_voted + hull_size),
        }

    def choose(self, *, frame: int, changed_pixels: int, hull_size: int, full_voted: int,
               mean_list: float) -> str:
        """'incremental' or 'full' for this frame."""
        pred = self.predict(changed_pixels=changed_pixels, hull_size=hull_size, full_voted=full_voted,
                            mean_list=mean_list)
        self._history.append(changed_pixels)
        if pred["full"] is None:
            return "full"
        inc, full = pred["incremental"], pred["full"]
        assert inc is not None
        best, other = ("incremental", "full") if inc <= full else ("full", "incremental")
        if best == "full" and len(self._history) == self._history.maxlen:
            h = self._history
            if max(h) - min(h) <= self.still_frac * max(h) + 16:
                return "incremental"
        p_best, p_other = (inc, full) if best == "incremental" else (full, inc)
        if frame - self.last_run[other] > self.refresh and p_other < 3 * p_best:
            return other
        return best

    def observe(self, path: str, ms: float, work: int, frame: int, *, changed_pixels: int = 0,
                updates: int = 0) -> None:
        """Record a measured frame of ``path``: ``ms`` wall time for ``work`` units."""
        r = ms / max(work, 1)
        old = self.rate[path]
        self.rate[path] = r if old is None else (1 - self.alpha) * old + self.alpha * r
        self.last_run[path] = frame
        if path == "incremental":
            self._history.clear()
            if changed_pixels > 0:
                v = updates / changed_pixels
                self.per_pixel = v if self.per_pixel is None else (1 - self.alpha) * self.per_pixel + self.alpha * v
