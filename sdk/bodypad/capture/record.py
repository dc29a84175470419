"""Recording a multi-view session that the recorded-input backend replays identically.

A session is a folder::

    session/
      session.json              what is in it (written last: its presence means complete)
      rig.toml                  the rig (CONVENTIONS §7), with each camera's device_id
      cam_01.mkv                one lossless FFV1 video per camera (or cam_01/ PNG frames)
      cam_01.timestamps.txt     one arrival time per frame, seconds (cam_01/timestamps.txt for PNG)
      …

Each camera's video holds exactly the frames it contributed to the recorded
frame sets, in order, and its timestamp file their arrival times (seconds
since the source opened, written at full precision). The recorded backend
(``bodypad_recorded.open_recording(rig.toml, videos, sync_tolerance_s=…)``)
regroups them by timestamps with the same rule the live synchroniser used
(see ``bodypad.capture.sync``: the earliest pending frame opens a window of
``sync_tolerance_s``, each camera's next frame inside it joins), so the
replay yields the same sets: same cameras present, the same pixels (FFV1 is
lossless; measured bit-exact with this OpenCV's FFmpeg), the same times.

The recorded backend stops at the first camera whose frames run out, so the
writer holds back sets missing a camera until a complete set follows, and
drops those still held at the end (``trimmed_tail_sets`` in
``session.json``): the session ends on a complete set and replays whole. A
camera missing for longer than :attr:`SessionWriter.max_pending` sets is
written anyway (a replay then ends where that camera's frames end).
:func:`session_sources` reads ``session.json`` and gives exactly those
arguments.

Atomicity: everything is written under ``.<name>.partial`` beside the
target and renamed to the target only when complete (videos closed,
``session.json`` written). A crash leaves only the ``.partial`` folder,
never a half-written session under the real name.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bodypad.capture.backend import FrameSet
from bodypad.errors import BodypadError, SourceError
from bodypad.models.camera import Rig

__all__ = ["SessionWriter", "SessionInfo", "session_sources", "SESSION_FORMAT", "CODECS"]

log = logging.getLogger(__name__)

SESSION_FORMAT = "bodypad-session"
SESSION_VERSION = 1
CODECS = ("ffv1", "png")
"""``ffv1``: one lossless FFV1 .mkv per camera; ``png``: one folder of lossless PNG frames per camera."""


@dataclass(frozen=True)
class SessionInfo:
    """A written session: where, how many sets, each camera's frame count, trailing incomplete sets dropped."""

    path: Path
    sets: int
    frames_per_camera: dict[str, int]
    codec: str
    trimmed: int = 0


class _CameraTrack:
    """One camera's video (or PNG folder) and timestamp file, under the temp folder."""

    def __init__(self, root: Path, name: str, codec: str, fps: float) -> None:
        self.name, self.root, self.codec, self.fps = name, root, codec, fps
        self.times: list[float] = []
        self._writer: Any = None
        self.size: tuple[int, int] | None = None
        self.video_name = f"{name}.mkv" if codec == "ffv1" else f"{name}"
        self.stamps_name = f"{name}.timestamps.txt" if codec == "ffv1" else f"{name}/timestamps.txt"

    def write(self, image: np.ndarray, t: float) -> None:
        import cv2  # noqa: PLC0415

        h, w = image.shape[:2]
        if self.size is None:
            self.size = (w, h)
            if self.codec == "ffv1":
                path = str(self.root / self.video_name)
                self._writer = cv2.VideoWriter(path, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"FFV1"), self.fps, (w, h))
                if not self._writer.isOpened():
                    raise BodypadError("this OpenCV cannot write FFV1 video; record with codec='png'")
            else:
                (self.root / self.video_name).mkdir()
        elif self.size != (w, h):
            raise SourceError(f"camera {self.name} changed resolution during the recording", field="source",
                              expected=f"{self.size[0]}x{self.size[1]}", got=f"{w}x{h}")
        if t in self.times[-1:] or (self.times and t < self.times[-1]):
            raise SourceError(f"camera {self.name}: frame times must increase to be replayed", field="source",
                              expected=f"> {self.times[-1]!r}", got=repr(t))
        if self.codec == "ffv1":
            self._writer.write(np.ascontiguousarray(image))
        else:
            p = self.root / self.video_name / f"{len(self.times):06d}.png"
            if not cv2.imwrite(str(p), image):
                raise BodypadError(f"cannot write {p}")
        self.times.append(float(t))

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        text = "# arrival time of each frame, seconds\n" + "".join(f"{t!r}\n" for t in self.times)
        (self.root / self.stamps_name).write_text(text, encoding="utf-8")


class SessionWriter:
    """Writes frame sets to a session folder (module doc). Use as a context manager.

    :param path: the session folder to create (must not exist unless ``overwrite``).
    :param rig: the cameras, in image order (written as ``rig.toml``).
    :param fps: nominal frame rate stored in the videos (times come from the timestamps).
    :param codec: ``"ffv1"`` (default) or ``"png"``.
    :param sync_tolerance_s: the tolerance the sets were grouped with (for the replay).
    :param source: what was recorded (a URI), for ``session.json``.

    Leaving the ``with`` block normally (or :meth:`close`) finishes the
    session and renames it into place; leaving it by an exception discards
    the partial folder (and a crash leaves it as ``.<name>.partial``).
    """

    max_pending = 30
    """Sets missing a camera held back (in memory: ~1 s, ~110 MB at 4×640×480) until a complete set follows."""

    def __init__(self, path: str | Path, rig: Rig, *, fps: float = 25.0, codec: str = "ffv1",
                 sync_tolerance_s: float = 0.02, source: str = "", overwrite: bool = False) -> None:
        if codec not in CODECS:
            raise SourceError("unknown recording codec", field="codec", expected=" or ".join(CODECS), got=codec)
        self.path = Path(path)
        if self.path.exists() and not overwrite:
            raise SourceError("the session folder already exists", file=self.path, expected="a new folder name",
                              got="an existing path")
        self.rig, self.fps, self.codec = rig, float(fps), codec
        self.tolerance, self.source = float(sync_tolerance_s), source
        self.tmp = self.path.parent / f".{self.path.name}.partial"
        if self.tmp.exists():
            shutil.rmtree(self.tmp)
        self.tmp.mkdir(parents=True)
        self._tracks = [_CameraTrack(self.tmp, c.name, codec, self.fps) for c in rig.cameras]
        self.sets = 0
        self._started = time.time()
        self._done = False
        self.info: SessionInfo | None = None
        self._pending: list[FrameSet] = []
        self.trimmed = 0

    def write(self, fs: FrameSet) -> None:
        """Add one frame set: each present camera's image with its arrival time.

        Arrival times come from ``fs.meta["frame_t"]`` (live backends) or else
        the set's ``t`` for every camera.
        """
        if self._done:
            raise BodypadError("the session is already finished")
        if len(fs.images) != len(self._tracks):
            raise SourceError("frame set and rig differ in camera count", field="source",
                              expected=str(len(self._tracks)), got=str(len(fs.images)))
        self._pending.append(fs)
        if all(fs.present) or len(self._pending) > self.max_pending:
            if not all(fs.present):
                log.warning("a camera has been missing for %d sets; a replay will end where its frames end",
                            len(self._pending))
            for p in self._pending:
                self._write_now(p)
            self._pending.clear()

    def _write_now(self, fs: FrameSet) -> None:
        times = fs.meta.get("frame_t") or [fs.t] * len(fs.images)
        for track, img, t in zip(self._tracks, fs.images, times):
            if img is not None:
                track.write(img, float(fs.t if t is None else t))
        self.sets += 1

    def close(self) -> SessionInfo:
        """Finish: close the videos, write timestamps, rig and ``session.json``, rename into place."""
        if self._done:
            if self.info is None:
                raise BodypadError("the session was discarded (abort()); nothing to finish")
            return self.info
        self.trimmed = len(self._pending)  # trailing sets missing a camera: a replay stops where a camera ends
        self._pending.clear()
        empty = [t.name for t in self._tracks if not t.times]
        if empty:
            self.abort()
            raise SourceError("no frame was recorded from some cameras; nothing to replay", field="source",
                              expected="every camera delivering frames", got=", ".join(empty))
        from bodypad.io.rigfile import save_rig  # noqa: PLC0415 - the rig writer of the calibration stage

        for t in self._tracks:
            t.close()
        rig = self.rig
        sizes = [t.size for t in self._tracks]
        if any(c.size != s for c, s in zip(rig.cameras, sizes)) and rig.metadata.get("calibrated") is False:
            from bodypad.capture.live import placeholder_rig  # noqa: PLC0415

            rig = placeholder_rig(rig.names, sizes=sizes, device_ids=[c.device_id for c in rig.cameras])  # type: ignore[arg-type]
        save_rig(rig, self.tmp / "rig.toml")
        manifest = {
            "format": SESSION_FORMAT, "version": SESSION_VERSION, "source": self.source,
            "started_unix": self._started, "finished_unix": time.time(), "fps": self.fps, "codec": self.codec,
            "sync_tolerance_s": self.tolerance, "sets": self.sets, "trimmed_tail_sets": self.trimmed, "rig": "rig.toml",
            "cameras": [{"name": t.name, "video": t.video_name, "timestamps": t.stamps_name, "frames": len(t.times),
                         "size": list(t.size or (0, 0)), "device_id": c.device_id}
                        for t, c in zip(self._tracks, rig.cameras)],
        }
        (self.tmp / "session.json").write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
        if self.path.exists():  # overwrite: only now, once the new session is complete
            shutil.rmtree(self.path) if self.path.is_dir() else self.path.unlink()
        os.replace(self.tmp, self.path)
        self._done = True
        self.info = SessionInfo(self.path, self.sets, {t.name: len(t.times) for t in self._tracks}, self.codec,
                                self.trimmed)
        log.info("recorded %d frame sets to %s", self.sets, self.path)
        return self.info

    def abort(self) -> None:
        """Discard everything written so far. Idempotent."""
        for t in self._tracks:
            if t._writer is not None:
                t._writer.release()
                t._writer = None
        shutil.rmtree(self.tmp, ignore_errors=True)
        self._done = True

    def __enter__(self) -> "SessionWriter":
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if self._done:
            return
        if exc_type is None:
            self.close()
        else:
            self.abort()


def session_sources(path: str | Path) -> dict[str, Any]:
    """What to pass the recorded backend to replay a session: ``rig``, ``videos``, ``sync_tolerance_s``, ``fps``.

    >>> import bodypad_recorded                                           # doctest: +SKIP
    >>> src = session_sources("session")                                  # doctest: +SKIP
    >>> rec = bodypad_recorded.open_recording(src["rig"], src["videos"],
    ...                                       sync_tolerance_s=src["sync_tolerance_s"])  # doctest: +SKIP

    Raises :class:`SourceError` when ``path`` is not a complete session.
    """
    root = Path(path)
    mpath = root / "session.json"
    if not mpath.is_file():
        partial = root.parent / f".{root.name}.partial"
        why = " (an unfinished recording is at " + str(partial) + ")" if partial.exists() else ""
        raise SourceError(f"not a complete bodypad session: no session.json{why}", file=root)
    try:
        m = json.loads(mpath.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise SourceError(f"session.json is unreadable: {exc}", file=mpath) from None
    if not isinstance(m, dict) or m.get("format") != SESSION_FORMAT:
        raise SourceError("not a bodypad session file", file=mpath, field="format", expected=SESSION_FORMAT,
                          got=repr(m.get("format") if isinstance(m, dict) else m))
    try:
        return {"rig": root / m["rig"], "videos": [root / c["video"] for c in m["cameras"]],
                "sync_tolerance_s": float(m["sync_tolerance_s"]), "fps": float(m["fps"]), "sets": int(m["sets"])}
    except (KeyError, TypeError, ValueError) as exc:
        raise SourceError(f"session.json is missing or has a bad field: {exc}", file=mpath) from None
