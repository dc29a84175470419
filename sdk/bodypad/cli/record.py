"""``bodypad record``: write a multi-view session (a lossless video per camera, timestamps, the rig).

    bodypad record --source camera://0,2 --out session --seconds 20
    bodypad record --source http://192.168.1.20:8080/video --out phone --frames 500
    bodypad record --source camera:// --rig rig.toml --out take1       (the rig's cameras by device_id)

The session replays through the recorded-input backend with the same frame
sets (see :mod:`bodypad.capture.record`). It is written under
``.<out>.partial`` and renamed to ``<out>`` only when complete; Ctrl-C ends
the recording normally.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
import time
from pathlib import Path

log = logging.getLogger(__name__)


@contextlib.contextmanager
def _stop_on_ctrl_c():
    """While recording, the first Ctrl-C asks the loop to stop between frame sets (an event), so it never
    lands between a camera's image and its timestamp: a KeyboardInterrupt raised inside a write once left
    a PNG session with 7 images and 6 timestamps, which replay refused. A second Ctrl-C interrupts at once."""
    stop = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def on_int(signum, frame):  # noqa: ARG001
        log.warning("interrupted: finishing the session (Ctrl-C again to stop at once)")
        stop.set()
        signal.signal(signal.SIGINT, previous)

    previous = signal.signal(signal.SIGINT, on_int)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, previous)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("record", help="record a multi-view session from cameras (lossless, with timestamps and rig)")
    p.add_argument("--source", required=True, help="a source URI: camera://0,1, http://…, rtsp://…, netcam://?url=…, …")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="the session folder to create")
    p.add_argument("--rig", type=Path, default=None, help="a rig/calibration file (default: the source's, or uncalibrated)")
    p.add_argument("--config", type=Path, default=None, help="a pad config file (its [capture] section is used)")
    p.add_argument("--seconds", type=float, default=None, help="stop after this many seconds of frames")
    p.add_argument("--frames", type=int, default=None, help="stop after this many frame sets")
    p.add_argument("--codec", choices=("ffv1", "png"), default="ffv1", help="lossless FFV1 .mkv (default) or PNG folders")
    p.add_argument("--overwrite", action="store_true", help="replace an existing session folder (once the new one is complete)")
    p.add_argument("--first-frame-timeout", type=float, default=None, metavar="S",
                   help="give up if no frame set comes within this many seconds (default: open + read timeouts + 5)")
    p.set_defaults(func=run)


def _scheme(source: str) -> str:
    from bodypad.errors import SourceError

    if "://" not in source:
        raise SourceError("a source is a URI like camera://0 or http://host:port/video", field="--source",
                          expected="scheme://…", got=source)
    return source.split("://", 1)[0].lower()


def run(args: argparse.Namespace) -> int:
    from bodypad.capture.record import SessionWriter
    from bodypad.errors import ConfigError
    from bodypad.models.config import load_config
    from bodypad.plugins import make_plugin_manager

    if args.seconds is not None and args.seconds <= 0:
        raise ConfigError("must be positive", field="--seconds", got=str(args.seconds))
    if args.frames is not None and args.frames <= 0:
        raise ConfigError("must be positive", field="--frames", got=str(args.frames))
    cfg = load_config(args.config)
    rig = None
    if args.rig is not None:
        from bodypad.io.rigfile import load_rig

        rig = load_rig(args.rig)
    factory = make_plugin_manager().backend(_scheme(args.source))
    first_timeout = args.first_frame_timeout or (cfg.capture.open_timeout_s + cfg.capture.read_timeout_s + 5.0)
    with factory(args.source, rig=rig, config=cfg) as backend:
        writer = SessionWriter(args.out, backend.rig, fps=float(getattr(backend, "fps", 25.0) or 25.0),
                               codec=args.codec, sync_tolerance_s=cfg.capture.sync_tolerance_s, source=args.source,
                               overwrite=args.overwrite)
        with writer, _stop_on_ctrl_c() as stop:
            t_first = None
            deadline = time.monotonic() + first_timeout
            try:
                while (args.frames is None or writer.sets + len(writer._pending) < args.frames) and not stop.is_set():
                    for ev in (backend.pop_events() if hasattr(backend, "pop_events") else []):
                        if ev.type in ("camera_lost", "camera_connected"):
                            log.warning("%s: %s %s", ev.camera, ev.type.replace("_", " "), getattr(ev, "reason", ""))
                    try:
                        fs = backend.read(timeout=0.5)
                    except TimeoutError:
                        if t_first is None and time.monotonic() > deadline:
                            print(f"bodypad record: no frames from {args.source} within {first_timeout:g} s; "
                                  "nothing recorded (is the camera connected? try `bodypad cameras`)", file=sys.stderr)
                            writer.abort()
                            return 1
                        continue
                    if fs is None:
                        break
                    t_first = fs.t if t_first is None else t_first
                    if args.seconds is not None and fs.t - t_first >= args.seconds:
                        break
                    writer.write(fs)
            except KeyboardInterrupt:
                log.warning("interrupted: finishing the session")
        status = backend.status() if hasattr(backend, "status") else {}
    info = writer.info
    if info is None:
        return 1
    print(f"recorded {info.sets} frame sets to {info.path} ({info.codec})")
    for name, n in info.frames_per_camera.items():
        st = status.get(name, {})
        extra = f", {st['drops']} dropped, {st.get('missing', 0)} sets missing it" if "drops" in st else ""
        print(f"  {name}: {n} frames{extra}")
    if info.trimmed:
        print(f"  ({info.trimmed} trailing sets missing a camera were left out, so the session ends complete)")
    return 0
