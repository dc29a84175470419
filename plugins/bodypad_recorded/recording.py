"""A recording as a camera backend: one video or image folder per camera, grouped into frame sets.

Rules (each deviation from a clean recording is logged as a warning):

- **Sources**: one per camera of the rig, in the rig's camera order: a video
  file OpenCV decodes, or a folder of images (``.png .jpg .jpeg .bmp .tif
  .tiff``, sorted by name). Their number must equal the rig's cameras and
  each must be readable, else :class:`bodypad.SourceError`.
- **Grouping by index** (the default): frame set ``i`` holds frame
  ``i + offsets[c]`` of camera ``c``. ``offsets`` (frames, default all 0) fix
  recordings that are not perfectly synchronised; a negative offset means the
  camera started late, so its image is ``None`` in the first sets. The set's
  time is ``i / fps``.
- **Grouping by timestamps**, when every source has a timestamp file: a
  video ``cam01.mp4`` may have ``cam01.timestamps.txt`` beside it, an image
  folder a ``timestamps.txt`` inside; one time in seconds per frame and line
  (``#`` comments and blank lines ignored). A set gathers, from the earliest
  pending frame, every camera's next frame within ``sync_tolerance_s`` of it;
  cameras with no frame that close are ``None`` in that set; its time is the
  earliest frame's timestamp. Offsets are not allowed with timestamps.
- **Different lengths**: the recording stops at the end of the shortest source
  (after offsets), with a warning naming the lengths.
- **Frame rate**: the first video's (a warning if the sources disagree), or
  ``fps`` when given (required for index grouping of image folders, else
  25 fps is assumed with a warning); with timestamps it is informational.
- **Image size ≠ calibration**: the rig is adapted per camera by
  :func:`bodypad.io.rigfile.adapt_to_image_size` (codec padding keeps the
  camera matrix, a resolution change scales it), with a warning; the
  backend's :attr:`RecordedBackend.rig` is the adapted rig — use it to project.

``FrameSet.meta`` holds ``"frames"`` (each camera's frame index in its
source, or None) and ``"frame_t"`` (each camera's frame time, seconds: its
timestamp, or the set's time when grouping by index; None when absent), as
live sets do.

The backend is not live (``live = False``): ``eval``/``track`` read every set.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from bodypad.capture.backend import Backend, FrameSet
from bodypad.errors import SourceError
from bodypad.io.rigfile import adapt_rig, load_rig
from bodypad.models.camera import Rig

__all__ = ["open_recording", "RecordedBackend", "read_timestamps", "group_by_timestamps", "IMAGE_SUFFIXES"]

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
DEFAULT_FPS = 25.0
DEFAULT_TOLERANCE_S = 0.02


def read_timestamps(path: Path) -> np.ndarray:
    """(N,) float64 seconds from a timestamp file (one number per line); SourceError naming the line if bad."""
    out = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        try:
            v = float(s.split(",")[0].split()[0])
        except ValueError:
            raise SourceError("not a time in seconds", file=path, field=f"line {n}", expected="a number",
                              got=repr(s)) from None
        if not np.isfinite(v):
            raise SourceError("not a finite time", file=path, field=f"line {n}", expected="a finite number", got=s)
        out.append(v)
    ts = np.asarray(out, dtype=np.float64)
    if ts.size == 0:
        raise SourceError("the timestamp file is empty", file=path, expected="one time in seconds per frame",
                          got="no times")
    if ts.size > 1 and np.any(np.diff(ts) <= 0):
        k = int(np.argmax(np.diff(ts) <= 0))
        raise SourceError("timestamps must increase", file=path, field=f"entry {k + 2}",
                          expected=f"> {ts[k]}", got=str(ts[k + 1]))
    return ts


def group_by_timestamps(stamps: Sequence[np.ndarray], tolerance: float):
    """Yield (t, frames) per frame set: ``frames[c]`` = camera c's frame index or None.

    ``stamps[c]``: (N_c,) increasing seconds. The earliest pending frame opens
    a window of ``tolerance`` seconds; each camera's next frame inside it
    joins. Stops when any camera has no frame left (the shortest source).
    """
    nxt = [0] * len(stamps)
    while all(k < len(t) for k, t in zip(nxt, stamps)):
        ts = [float(t[k]) for k, t in zip(nxt, stamps)]
        t0 = min(ts)
        frames: list[int | None] = []
        for c, t in enumerate(ts):
            if t <= t0 + tolerance:
                frames.append(nxt[c])
                nxt[c] += 1
            else:
                frames.append(None)
        yield t0, tuple(frames)


class _Source:
    """One camera's frames, read in order. ``n`` frames of ``size`` (w, h); ``fps`` or None."""

    path: Path
    n: int
    size: tuple[int, int]
    fps: float | None
    timestamps: np.ndarray | None

    def read(self) -> np.ndarray | None:  # next frame, BGR uint8
        raise NotImplementedError

    def skip(self, k: int) -> None:
        for _ in range(k):
            self.read()

    def close(self) -> None:
        pass


class _Video(_Source):
    def __init__(self, path: Path) -> None:
        self.path = path
        self.cap = cv2.VideoCapture(str(path))
        if not self.cap.isOpened():
            raise SourceError("cannot open the video", file=path, expected="a video file OpenCV can decode",
                              got="unreadable or missing file")
        ok, first = self.cap.read()
        if not ok or first is None:
            self.cap.release()
            raise SourceError("the video has no readable frame", file=path, expected="at least one frame",
                              got="none")
        self._pending: np.ndarray | None = first
        self.size = (first.shape[1], first.shape[0])
        fps = self.cap.get(cv2.CAP_PROP_FPS)
        self.fps = float(fps) if fps and np.isfinite(fps) and fps > 0 else None
        n = int(self.cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self.n = n if n > 0 else 10**9  # unknown: read until the decoder stops
        side = path.with_name(path.stem + ".timestamps.txt")
        self.timestamps = read_timestamps(side) if side.is_file() else None
        if self.timestamps is not None:
            self.n = min(self.n, len(self.timestamps))

    def read(self) -> np.ndarray | None:
        if self._pending is not None:
            im, self._pending = self._pending, None
            return im
        ok, im = self.cap.read()
        return im if ok else None

    def skip(self, k: int) -> None:
        if k > 0 and self._pending is not None:
            self._pending = None
            k -= 1
        for _ in range(k):
            self.cap.grab()

    def close(self) -> None:
        self.cap.release()


class _Images(_Source):
    def __init__(self, path: Path) -> None:
        self.path = path
        self.files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.files:
            raise SourceError("the folder has no images", file=path,
                              expected=f"image files ({', '.join(IMAGE_SUFFIXES)})", got="none")
        first = self._load(self.files[0])
        self.size = (first.shape[1], first.shape[0])
        self.n = len(self.files)
        self.fps = None
        self._i = 0
        side = path / "timestamps.txt"
        self.timestamps = read_timestamps(side) if side.is_file() else None
        if self.timestamps is not None and len(self.timestamps) != self.n:
            raise SourceError("one timestamp per image is needed", file=side, expected=f"{self.n} timestamps",
                              got=str(len(self.timestamps)))

    def _load(self, p: Path) -> np.ndarray:
        im = cv2.imread(str(p), cv2.IMREAD_COLOR)
        if im is None:
            raise SourceError("cannot read the image", file=p, expected="an image file OpenCV reads",
                              got="unreadable file")
        return im

    def read(self) -> np.ndarray | None:
        if self._i >= self.n:
            return None
        im = self._load(self.files[self._i])
        self._i += 1
        return im

    def skip(self, k: int) -> None:
        self._i += k


def _open_source(path: str | Path) -> _Source:
    p = Path(path)
    if p.is_dir():
        return _Images(p)
    if not p.exists():
        raise SourceError("no such video or image folder", file=p, expected="an existing file or folder",
                          got="nothing there")
    return _Video(p)


class RecordedBackend(Backend):
    """Frame sets from a recording (see the module docstring for the rules).

    Attributes: ``rig`` (adapted to the images' sizes), ``fps``, ``n_frames``
    (number of frame sets), ``mode`` ("index" or "timestamps"), ``sources``
    (the paths), ``live = False``.
    """

    live = False

    def __init__(self, rig: Rig, sources: Sequence[_Source], *, offsets: Sequence[int] | None = None,
                 fps: float | None = None, sync_tolerance_s: float | None = None) -> None:
        self._src = list(sources)
        self.sources = [s.path for s in self._src]
        self.rig = adapt_rig(rig, [s.size for s in self._src], sources=[str(s.path) for s in self._src])
        self.tolerance = float(sync_tolerance_s if sync_tolerance_s is not None else DEFAULT_TOLERANCE_S)
        stamped = [s.timestamps is not None for s in self._src]
        self.mode = "timestamps" if all(stamped) else "index"
        if any(stamped) and not all(stamped):
            log.warning("only some sources have timestamps (%s); grouping frames by index",
                        ", ".join(str(s.path) for s in self._src if s.timestamps is not None))
        if self.mode == "timestamps" and offsets is not None and any(offsets):
            raise SourceError("frame offsets cannot be combined with timestamps (the timestamps synchronise)",
                              field="offsets", expected="no offsets", got=str(list(offsets)))
        C = len(self._src)
        self.offsets = [0] * C if offsets is None else [int(o) for o in offsets]
        if len(self.offsets) != C:
            raise SourceError("one offset per camera is needed", field="offsets", expected=f"{C} integers",
                              got=f"{len(self.offsets)}")
        self.fps = self._frame_rate(fps)
        lengths = [s.n - o for s, o in zip(self._src, self.offsets)]
        if self.mode == "index":
            self.n_frames = max(0, min(lengths))
            if len(set(lengths)) > 1:
                log.warning("sources have different lengths (%s frames after offsets); stopping at the shortest, %d",
                            ", ".join(str(n) for n in lengths), self.n_frames)
            for s, o in zip(self._src, self.offsets):
                if o > 0:
                    s.skip(o)
        else:
            stamps = [s.timestamps[: s.n] for s in self._src]  # type: ignore[index]
            ends = [float(t[-1]) for t in stamps]
            if max(ends) - min(ends) > self.tolerance:
                log.warning("sources end at different times (%s s); stopping at the shortest",
                            ", ".join(f"{e:.3f}" for e in ends))
            self._groups = list(group_by_timestamps(stamps, self.tolerance))
            self.n_frames = len(self._groups)
        self._i = 0
        self._closed = False

    def _frame_rate(self, fps: float | None) -> float:
        rates = [s.fps for s in self._src if s.fps is not None]
        if fps is not None:
            if not (np.isfinite(fps) and fps > 0):
                raise SourceError("fps must be positive", field="fps", expected="> 0", got=str(fps))
            return float(fps)
        if self.mode == "timestamps":
            diffs = [np.diff(s.timestamps) for s in self._src if len(s.timestamps) > 1]  # type: ignore[arg-type]
            d = np.concatenate(diffs) if diffs else np.zeros(0)
            return float(1.0 / np.median(d)) if d.size else (rates[0] if rates else DEFAULT_FPS)
        if not rates:
            log.warning("the recording has no frame rate; assuming %.0f fps (pass fps=…)", DEFAULT_FPS)
            return DEFAULT_FPS
        if max(rates) - min(rates) > 1e-3 * max(rates):
            log.warning("sources have different frame rates (%s); using the first, %.3f fps",
                        ", ".join(f"{r:.3f}" for r in rates), rates[0])
        return float(rates[0])

    def __len__(self) -> int:
        """Number of frame sets the recording yields (fewer if a video holds fewer frames than it claims)."""
        return max(self.n_frames, 0)

    def read(self, timeout: float | None = None) -> FrameSet | None:
        """The next frame set, or ``None`` at the end (``timeout`` is ignored: nothing is live)."""
        if self._closed:
            return None
        return self._read_index() if self.mode == "index" else self._read_stamped()

    def _read_index(self) -> FrameSet | None:
        i = self._i
        if i >= self.n_frames:
            return None
        images: list[np.ndarray | None] = []
        frames: list[int | None] = []
        for s, o in zip(self._src, self.offsets):
            k = i + o
            if k < 0:
                images.append(None)
                frames.append(None)
                continue
            im = s.read()
            if im is None:  # the container promised more frames than it holds
                log.warning("%s ended early at frame %d; recording stops here", s.path, k)
                self.n_frames = i
                return None
            images.append(im)
            frames.append(k)
        self._i += 1
        t = i / self.fps
        return FrameSet(index=i, t=t, images=tuple(images), arrival=time.perf_counter(),
                        meta={"frames": tuple(frames), "frame_t": [t if k is not None else None for k in frames]})

    def _read_stamped(self) -> FrameSet | None:
        i = self._i
        if i >= len(self._groups):
            return None
        t0, frames = self._groups[i]
        images: list[np.ndarray | None] = []
        for s, k in zip(self._src, frames):
            if k is None:
                images.append(None)
                continue
            im = s.read()  # frames are consumed in order: k is always this source's next frame
            if im is None:
                log.warning("%s ended early at frame %d; recording stops here", s.path, k)
                self._groups = self._groups[:i]
                self.n_frames = i
                return None
            images.append(im)
        self._i += 1
        frame_t = [float(src.timestamps[k]) if k is not None else None  # type: ignore[index]
                   for src, k in zip(self._src, frames)]
        return FrameSet(index=i, t=t0, images=tuple(images), arrival=time.perf_counter(),
                        meta={"frames": frames, "frame_t": frame_t})

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            for s in self._src:
                s.close()


def open_recording(rig_or_path: Rig | str | Path, videos: Sequence[str | Path], *,
                   offsets: Sequence[int] | None = None, fps: float | None = None,
                   sync_tolerance_s: float | None = None) -> RecordedBackend:
    """Open a recording: a rig (or any calibration file) and one video / image folder per camera.

    Parameters
    ----------
    rig_or_path:
        A :class:`Rig` or a calibration file (any format ``load_rig`` reads).
    videos:
        One video file or image-sequence folder per camera, in the rig's order.
    offsets:
        Per-camera frame offsets (index grouping): set ``i`` uses frame
        ``i + offsets[c]`` of camera ``c``.
    fps:
        Frame rate to use instead of the videos' (needed for image folders).
    sync_tolerance_s:
        Timestamp grouping tolerance, seconds (default 0.02).

    Raises
    ------
    bodypad.SourceError
        Wrong number of sources, unreadable sources, bad offsets or timestamps.
    bodypad.RigError
        The calibration file is wrong.
    """
    rig = rig_or_path if isinstance(rig_or_path, Rig) else load_rig(rig_or_path)
    videos = list(videos)
    if len(videos) != len(rig):
        raise SourceError("one video or image folder per camera is needed", field="videos",
                          expected=f"{len(rig)} ({', '.join(rig.names)})", got=f"{len(videos)}")
    opened: list[_Source] = []
    try:
        for v in videos:
            opened.append(_open_source(v))
        return RecordedBackend(rig, opened, offsets=offsets, fps=fps, sync_tolerance_s=sync_tolerance_s)
    except BaseException:
        for s in opened:
            s.close()
        raise
