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

    Each path's time is modelled as ``a + r · work`` (a fixed cost per
    frame plus a cost per unit), fitted by exponentially weighted least
    squares over its measured frames (a plain ratio until the work has
    varied). Extra rules keep the models honest:

    - *refresh*: a path not run for ``refresh`` frames runs once if it is
      predicted at most 3× slower;
    - *probing*: while the full path wins by more than 2×, the changed
      pixels are counted only every ``probe_every`` frames;
    - *still scene*: while the full path wins, the incremental state falls
      behind (its XOR is against older masks). If the number of changed
      pixels against that state stays constant for ``still_frames`` frames,
      the scene is not moving: one incremental frame catches up, after which
      the incremental path costs only what really changes.
    """

    def __init__(self, *, alpha: float = 0.2, refresh: int = 50, still_frames: int = 5,
                 still_frac: float = 0.02, probe_every: int = 4) -> None:
        self.alpha = alpha
        self.refresh = refresh
        self.still_frac = still_frac
        self._fit: dict[str, list[float] | None] = {"incremental": None, "full": None}  # S0, Sw, St, Sww, Swt
        self.per_pixel: float | None = None
        self.last_run = {"incremental": -(10**9), "full": -(10**9)}
        self._history: deque[int] = deque(maxlen=still_frames)
        self.probe_every = probe_every
        self._margin = 0.0  # last predicted incremental / full time
        self._skipped = 0

    def needs_count(self) -> bool:
        """Whether this frame needs a fresh count of changed pixels (an XOR per camera).

        While the full path wins by more than 2× the count is refreshed only
        every ``probe_every`` frames (the XOR is then pure overhead);
        :meth:`choose` is then told to go on with the full path.
        """
        if self._margin > 2.0 and self._skipped < self.probe_every - 1:
            self._skipped += 1
            return False
        self._skipped = 0
        return True

    def predict(self, *, changed_pixels: int, hull_size: int, full_voted: int,
                mean_list: float) -> dict[str, float | None]:
        """Predicted ms per path (None = never measured)."""
        vpp = self.per_pixel if self.per_pixel is not None else mean_list
        full = self._model("full")
        inc = self._model("incremental") or full  # never measured: assume the full path's costs
        w_inc, w_full = changed_pixels * vpp + hull_size, full_voted + hull_size
        return {
            "incremental": None if inc is None else inc[0] + inc[1] * w_inc,
            "full": None if full is None else full[0] + full[1] * w_full,
        }

    def _model(self, path: str) -> tuple[float, float] | None:
        """(a ms, r ms per unit) of ``path``, or None if never measured."""
        f = self._fit[path]
        if f is None:
            return None
        s0, sw, st, sww, swt = f
        mw, mt = sw / s0, st / s0
        var = sww / s0 - mw * mw
        if s0 >= 2 and var > (0.05 * mw) ** 2:
            r = max((swt / s0 - mw * mt) / var, 0.0)
            return max(mt - r * mw, 0.0), r
        return 0.0, mt / max(mw, 1.0)

    @property
    def rate(self) -> dict[str, float | None]:
        """ms per work unit of each path at its mean measured work (None = never measured)."""
        out: dict[str, float | None] = {}
        for p in self._fit:
            m, f = self._model(p), self._fit[p]
            out[p] = None if m is None or f is None else m[0] / max(f[1] / f[0], 1.0) + m[1]
        return out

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
        self._margin = inc / max(full, 1e-9)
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
        w = float(work)
        f = self._fit[path]
        if f is None:
            f = self._fit[path] = [0.0] * 5
        k = 1.0 - self.alpha
        for i, x in enumerate((1.0, w, ms, w * w, w * ms)):
            f[i] = k * f[i] + x
        self.last_run[path] = frame
        if path == "incremental":
            self._history.clear()
            if changed_pixels > 0:
                v = updates / changed_pixels
                self.per_pixel = v if self.per_pixel is None else (1 - self.alpha) * self.per_pixel + self.alpha * v
