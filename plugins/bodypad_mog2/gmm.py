"""OpenCV's MOG2, compiled (numba) over a whole frame's tiles in one call, with a read-only detection step.

:class:`TiledGmm` holds one camera's Gaussian mixtures for every pixel and
updates them exactly as OpenCV's ``BackgroundSubtractorMOG2`` (OpenCV 4.x/5.x
``MOG2Invoker``, shadow detection off) would, one model per ``tile`` square:
the same float32 operations in the same order, so masks, models and
background images are OpenCV's bit for bit at every learning rate above 0
(``tests/segment/test_gmm.py`` runs both side by side). Per tile it keeps
OpenCV's frame counter, so a tile's first frames learn at OpenCV's
``1 / min(2 n, history)`` whatever rate is asked, and a rate ≥ 1 restarts it.

**The one difference, on purpose: at learning rate 0 the model is not
touched.** OpenCV still runs its whole update at rate 0; every operation is
then the identity except the weights' renormalisation (a multiplication by
``1 / Σw``, where Σw is 1 within an ulp or two), so OpenCV's weights drift by
ulps while nothing is learnt. :meth:`TiledGmm.apply` at rate 0 (the
segmenter's detection in the player's region, most of its MOG2 work) only
decides — the decision of OpenCV's loop on the same model, stopping at the
first mode that decides it — and writes nothing back: it reads ~16 bytes a
background pixel instead of reading and writing all of its modes, ~2.5×
faster. Decisions are OpenCV's on the same model; after rate-0 frames the
two models differ by those ulps, which moves a decision only if a pixel's
cumulative weight sits on ``background_ratio`` to the ulp.

Layout (mode-major, so a pixel whose first mode decides reads one 16-byte
record): ``weight`` (M, H, W) float32; ``model`` (M, H, W, 4) float32 =
(variance, mean of channel 0, 1, 2); ``used`` (H, W) uint8 modes in use.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["TiledGmm", "warm_up"]

f32 = np.float32
_EPS = f32(np.finfo(np.float32).eps)       # OpenCV's FLT_EPSILON
_CT = float(np.float32(0.05))               # OpenCV's fCT (float 0.05f), promoted to double in its prune
_TB = f32(0.9)                              # backgroundRatio (OpenCV's default, 0.9f)
_TG = f32(9.0)                              # varThresholdGen (3 sigma)
_VAR_INIT = f32(15.0)                       # fVarInit
_VAR_MAX = f32(75.0)                        # fVarMax (5 × fVarInit)
_NB = dict(cache=True, nogil=True, error_model="numpy")   # numpy's IEEE semantics (1/0 = inf, as C++)


@nb.njit(**_NB)
def _swap(weight, model, i, y, x):
    t = weight[i, y, x]
    weight[i, y, x] = weight[i - 1, y, x]
    weight[i - 1, y, x] = t
    for c in range(4):
        t = model[i, y, x, c]
        model[i, y, x, c] = model[i - 1, y, x, c]
        model[i - 1, y, x, c] = t


@nb.njit(**_NB)
def _bounds(tiles, k, tile, shape):
    """Rows ya:yb and columns xa:xb of the k-th listed tile, cut at the frame's edge."""
    ya = tiles[k, 0] * tile
    xa = tiles[k, 1] * tile
    return ya, min(ya + tile, shape[0]), xa, min(xa + tile, shape[1])


@nb.njit(**_NB)
def _learn(img, x0, y0, tiles, tile, alphas, prunes, weight, model, used, out, tb, big_tb, tg, var_init, var_min,
           var_max):
    """OpenCV's MOG2Invoker on each listed tile (row, col) at its own learning rate; ``img``/``out`` are the
    region's crop (top-left at x0, y0) and its mask."""
    nmix = weight.shape[0]
    for k in range(tiles.shape[0]):
        ya, yb, xa, xb = _bounds(tiles, k, tile, used.shape)
        alpha = alphas[k]
        prune = prunes[k]
        alpha1 = f32(1.0) - alpha
        for y in range(ya, yb):
            for x in range(xa, xb):
                p0 = f32(img[y - y0, x - x0, 0])
                p1 = f32(img[y - y0, x - x0, 1])
                p2 = f32(img[y - y0, x - x0, 2])
                background = False
                fits = False
                nmodes = np.int64(used[y, x])
                total = f32(0.0)
                mode = 0
                while mode < nmodes:
                    wgt = alpha1 * weight[mode, y, x] + prune
                    swaps = 0
                    if not fits:
                        var = model[mode, y, x, 0]
                        d0 = model[mode, y, x, 1] - p0
                        d1 = model[mode, y, x, 2] - p1
                        d2 = model[mode, y, x, 3] - p2
                        dist2 = d0 * d0 + d1 * d1 + d2 * d2
                        if total < big_tb and dist2 < tb * var:
                            background = True
                        if dist2 < tg * var:
                            fits = True
                            wgt += alpha
                            kk = alpha / wgt
                            model[mode, y, x, 1] -= kk * d0
                            model[mode, y, x, 2] -= kk * d1
                            model[mode, y, x, 3] -= kk * d2
                            varnew = var + kk * (dist2 - var)
                            varnew = max(varnew, var_min)
                            varnew = min(varnew, var_max)
                            model[mode, y, x, 0] = varnew
                            for i in range(mode, 0, -1):
                                if wgt < weight[i - 1, y, x]:
                                    break
                                swaps += 1
                                _swap(weight, model, i, y, x)
                    if wgt < -prune:
                        wgt = f32(0.0)
                        nmodes -= 1
                    weight[mode - swaps, y, x] = wgt
                    total += wgt
                    mode += 1
                inv = f32(0.0)
                if abs(total) > _EPS:
                    inv = f32(1.0) / total
                for m in range(nmodes):
                    weight[m, y, x] *= inv
                if not fits and alpha > f32(0.0):
                    if nmodes == nmix:
                        m = nmix - 1
                    else:
                        m = nmodes
                        nmodes += 1
                    if nmodes == 1:
                        weight[m, y, x] = f32(1.0)
                    else:
                        weight[m, y, x] = alpha
                        for i in range(nmodes - 1):
                            weight[i, y, x] *= alpha1
                    model[m, y, x, 0] = var_init
                    model[m, y, x, 1] = p0
                    model[m, y, x, 2] = p1
                    model[m, y, x, 3] = p2
                    for i in range(nmodes - 1, 0, -1):
                        if alpha < weight[i - 1, y, x]:
                            break
                        _swap(weight, model, i, y, x)
                used[y, x] = nmodes
                out[y - y0, x - x0] = 0 if background else 255


@nb.njit(**_NB)
def _detect(img, x0, y0, tiles, tile, weight, model, used, out, tb, big_tb, tg):
    """The decision of OpenCV's loop at learning rate 0, read-only: the modes in order until one is close
    enough for the background (dist² < Tb·var while the weight before it is < TB) or fits it (dist² < Tg·var:
    OpenCV examines no mode after a fit), or the weight before the next reaches TB."""
    for k in range(tiles.shape[0]):
        ya, yb, xa, xb = _bounds(tiles, k, tile, used.shape)
        for y in range(ya, yb):
            for x in range(xa, xb):
                p0 = f32(img[y - y0, x - x0, 0])
                p1 = f32(img[y - y0, x - x0, 1])
                p2 = f32(img[y - y0, x - x0, 2])
                res = 255
                total = f32(0.0)
                for mode in range(used[y, x]):
                    if not total < big_tb:
                        break
                    var = model[mode, y, x, 0]
                    d0 = model[mode, y, x, 1] - p0
                    d1 = model[mode, y, x, 2] - p1
                    d2 = model[mode, y, x, 3] - p2
                    dist2 = d0 * d0 + d1 * d1 + d2 * d2
                    if dist2 < tb * var:
                        res = 0
                        break
                    if dist2 < tg * var:
                        break
                    total += weight[mode, y, x]
                out[y - y0, x - x0] = res


@nb.njit(**_NB)
def _background(x0, y0, x1, y1, weight, model, used, big_tb, out):
    """OpenCV's getBackgroundImage_intern<uchar, 3> on a region: the weighted mean of the modes up to the
    background ratio, rounded half to even (cvRound) and saturated."""
    for y in range(y0, y1):
        for x in range(x0, x1):
            m0 = f32(0.0)
            m1 = f32(0.0)
            m2 = f32(0.0)
            total = f32(0.0)
            for mode in range(used[y, x]):
                w = weight[mode, y, x]
                m0 += w * model[mode, y, x, 1]
                m1 += w * model[mode, y, x, 2]
                m2 += w * model[mode, y, x, 3]
                total += w
                if total > big_tb:
                    break
            inv = f32(0.0)
            if abs(total) > _EPS:
                inv = f32(1.0) / total
            out[y - y0, x - x0, 0] = min(max(np.rint(m0 * inv), f32(0.0)), f32(255.0))
            out[y - y0, x - x0, 1] = min(max(np.rint(m1 * inv), f32(0.0)), f32(255.0))
            out[y - y0, x - x0, 2] = min(max(np.rint(m2 * inv), f32(0.0)), f32(255.0))


class TiledGmm:
    """One camera's MOG2 over a ``width`` × ``height`` frame, as independent ``tile`` × ``tile`` models.

    :param history: OpenCV's ``history`` (the first frames' learning rate is ``1 / min(2 n, history)``).
    :param var_threshold: ``varThreshold`` (Tb), squared Mahalanobis distance of the background test.
    :param mixtures: ``nmixtures``, Gaussians per pixel.
    :param var_min: ``varMin``, the variance floor.
    Every other parameter is OpenCV's default (background ratio 0.9, Tg 9, initial variance 15, maximum 75,
    complexity reduction 0.05), as :class:`bodypad_mog2.plugin.Mog2Extractor` creates its OpenCV models.
    """

    def __init__(self, width: int, height: int, tile: int, *, history: int, var_threshold: float, mixtures: int,
                 var_min: float) -> None:
        self.size = (int(width), int(height))
        self.tile = int(tile)
        self.history = int(history)
        self.tb = f32(var_threshold)
        self.var_min = f32(min(var_min, float(_VAR_MAX)))
        self.var_max = f32(max(var_min, float(_VAR_MAX)))
        m = int(mixtures)
        self.weight = np.zeros((m, height, width), f32)
        self.model = np.zeros((m, height, width, 4), f32)
        self.used = np.zeros((height, width), np.uint8)
        self.frames = np.zeros((-(-height // tile), -(-width // tile)), np.int64)   # OpenCV's nframes per tile

    def apply(self, image: np.ndarray, x0: int, y0: int, tiles: np.ndarray, rate: float, out: np.ndarray) -> None:
        """Run the listed tiles ((K, 2) int64 rows and columns, absolute) of the crop ``image`` whose top-left
        is (x0, y0), writing their masks (0/255) into ``out`` (the crop's size); only they learn."""
        if len(tiles) == 0:
            return
        r, q = tiles[:, 0], tiles[:, 1]
        if rate >= 1:                               # OpenCV: a rate >= 1 re-initialises the model
            t = self.tile
            for rr, qq in zip(r.tolist(), q.tolist()):
                self.used[rr * t:(rr + 1) * t, qq * t:(qq + 1) * t] = 0
            self.frames[r, q] = 0
        n = self.frames[r, q] + 1
        self.frames[r, q] = n
        first = n <= 1
        if rate == 0 and not first.any():
            _detect(image, x0, y0, tiles, self.tile, self.weight, self.model, self.used, out, self.tb, _TB, _TG)
            return
        # OpenCV's rate for each tile, in double as OpenCV computes it; its prune is float(-rate * fCT)
        alphas = np.where(first | (rate < 0), 1.0 / np.minimum(2 * n, self.history), rate)
        learn = alphas > 0
        if not learn.all():                          # rate 0 on tiles past their first frame: read-only
            _detect(image, x0, y0, np.ascontiguousarray(tiles[~learn]), self.tile, self.weight, self.model,
                    self.used, out, self.tb, _TB, _TG)
            tiles, alphas = np.ascontiguousarray(tiles[learn]), alphas[learn]
        _learn(image, x0, y0, tiles, self.tile, alphas.astype(f32), (-alphas * _CT).astype(f32), self.weight,
               self.model, self.used, out, self.tb, _TB, _TG, _VAR_INIT, self.var_min, self.var_max)

    def background(self, x0: int, y0: int, x1: int, y1: int, out: np.ndarray) -> None:
        """The region's background image (OpenCV's ``getBackgroundImage``) into ``out`` ((y1−y0, x1−x0, 3) uint8)."""
        _background(x0, y0, x1, y1, self.weight, self.model, self.used, _TB, out)


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel on a tiny frame, so no camera frame pays for it: each
    in both array layouts it meets (a whole image is C-contiguous, a region's crop of it is not; numba compiles
    one version per layout — ``tests/segment/test_gmm.py`` checks that a segmenter's frames add none)."""
    g = TiledGmm(8, 8, 4, history=500, var_threshold=6.0, mixtures=3, var_min=4.0)
    whole = np.zeros((8, 16, 3), np.uint8)
    tiles = np.array([[0, 0], [0, 1], [1, 0], [1, 1]], np.int64)
    for img in (whole[:, :8], np.ascontiguousarray(whole[:, :8])):     # a crop (layout 'A'), a whole image
        out = np.empty((8, 8), np.uint8)
        g.apply(img, 0, 0, tiles, 0.5, out)
        g.apply(img, 0, 0, tiles, 0.0, out)
    bg = np.empty((8, 8, 3), np.uint8)
    g.background(0, 0, 8, 8, bg)
    g.background(0, 0, 4, 8, bg[:, :4])
