"""USB camera discovery with a stable identity, and hot-plug by polling.

``/dev/videoN`` numbers change between boots and replugs, so a calibration
bound to ``/dev/video2`` may silently follow the wrong camera. bodypad names a
camera by a **stable id** stored in rig files (``CameraSpec.device_id``):

* ``usb:<vid>:<pid>:sn:<serial>`` when the camera reports a serial number —
  it follows the physical camera to any port;
* ``usb:<vid>:<pid>:port:<bus>-<ports>`` (e.g. ``port:1-2.3``) otherwise — it
  follows the USB port, so keep that camera in the same socket.

Two sources are merged, keyed by the port path:

* **pyusb** (libusb): every device whose device class is Video (0x0E), or any
  of whose interfaces is (UVC webcams report 0xEF "miscellaneous" with an
  interface association and 0x0E interfaces); vendor/product, strings
  (manufacturer, product, serial — reading them needs permission on the
  device node), bus and port path.
* **sysfs** (Linux, no permission needed): ``/sys/class/video4linux/videoN``
  → its USB interface → its USB device (idVendor, idProduct, serial,
  manufacturer, product); this maps each camera to its ``/dev/video`` capture
  node and skips UVC metadata nodes.

Nothing here raises for a missing libusb, unreadable strings or a missing
serial: each becomes a line in :attr:`Discovery.problems` with the fix.
pyusb has no hot-plug notification; :class:`UsbWatcher` polls and reports
``camera_connected`` / ``camera_lost`` events.
"""

from __future__ import annotations

import errno as errno_mod
import logging
import os
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

from bodypad.models.events import CameraConnectedEvent, CameraLostEvent

__all__ = [
    "UsbCamera", "Discovery", "discover", "stable_id", "find_camera", "capture_nodes", "UsbWatcher",
    "VIDEO_CLASS", "MISC_CLASS", "UDEV_RULE", "UDEV_RULE_PATH",
]

log = logging.getLogger(__name__)

VIDEO_CLASS = 0x0E
"""USB class code of Video devices and interfaces (UVC)."""
MISC_CLASS = 0xEF
"""USB "miscellaneous" device class: composite devices with interface associations (most webcams)."""

UDEV_RULE_PATH = "/etc/udev/rules.d/70-bodypad-cameras.rules"
UDEV_RULE = (
    '# bodypad: let the logged-in user read USB video devices (serial numbers, strings)\n'
    'SUBSYSTEM=="usb", ENV{DEVTYPE}=="usb_device", ENV{ID_USB_INTERFACES}=="*:0e????:*", '
    'MODE="0664", TAG+="uaccess"\n'
    '# and open the /dev/video nodes\n'
    'SUBSYSTEM=="video4linux", MODE="0660", TAG+="uaccess"\n'
)
"""A udev rule that gives the seat's user access to USB video devices (see docs/cameras.md)."""

_FIX_PERMISSION = (
    f"fix: install the udev rule from docs/cameras.md as {UDEV_RULE_PATH}, run "
    "'sudo udevadm control --reload && sudo udevadm trigger', and replug the camera"
)
_FIX_LIBUSB = "fix: install libusb (Debian/Ubuntu: sudo apt-get install libusb-1.0-0; macOS: brew install libusb)"


def stable_id(vendor_id: int, product_id: int, serial: str | None, port_path: str | None) -> str | None:
    """bodypad's stable camera id: by serial if known, else by port path, else ``None``."""
    if serial and serial.strip():
        s = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in serial.strip())
        return f"usb:{vendor_id:04x}:{product_id:04x}:sn:{s}"
    if port_path:
        return f"usb:{vendor_id:04x}:{product_id:04x}:port:{port_path}"
    return None


@dataclass(frozen=True)
class UsbCamera:
    """One USB video device.

    ``port_path`` is the kernel's name of its position in the USB tree,
    ``<bus>-<port>[.<port>…]`` (``1-2.3``: bus 1, root port 2, hub port 3).
    ``video_nodes`` are its capture nodes (``/dev/videoN``), metadata nodes
    excluded; empty when unknown (no sysfs, or not bound to uvcvideo).
    """

    vendor_id: int
    product_id: int
    manufacturer: str | None = None
    product: str | None = None
    serial: str | None = None
    bus: int | None = None
    port_path: str | None = None
    video_nodes: tuple[str, ...] = ()
    sources: tuple[str, ...] = ()

    @property
    def device_id(self) -> str | None:
        return stable_id(self.vendor_id, self.product_id, self.serial, self.port_path)

    @property
    def label(self) -> str:
        name = " ".join(x for x in (self.manufacturer, self.product) if x) or "USB camera"
        return f"{name} ({self.vendor_id:04x}:{self.product_id:04x})"

    def as_dict(self) -> dict[str, Any]:
        return {
            "device_id": self.device_id, "label": self.label,
            "vendor_id": f"{self.vendor_id:04x}", "product_id": f"{self.product_id:04x}",
            "manufacturer": self.manufacturer, "product": self.product, "serial": self.serial,
            "bus": self.bus, "port_path": self.port_path, "video_nodes": list(self.video_nodes),
            "sources": list(self.sources),
        }


@dataclass(frozen=True)
class Discovery:
    """What :func:`discover` found, and what stood in its way (each problem with its fix)."""

    cameras: tuple[UsbCamera, ...] = ()
    problems: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return {"cameras": [c.as_dict() for c in self.cameras], "problems": list(self.problems)}


# --- pyusb -------------------------------------------------------------------------------


def _is_video_device(dev: Any) -> bool:
    if dev.bDeviceClass == VIDEO_CLASS:
        return True
    if dev.bDeviceClass not in (0x00, MISC_CLASS):  # class defined per interface, or IAD composite
        return False
    try:
        for cfg in dev:
            for intf in cfg:
                if intf.bInterfaceClass == VIDEO_CLASS:
                    return True
    except Exception as exc:  # a descriptor we cannot read: not ours to judge
        log.debug("cannot read configuration of %04x:%04x: %s", dev.idVendor, dev.idProduct, exc)
    return False


def _port_path(bus: int | None, ports: Any) -> str | None:
    if bus is None or not ports:
        return None
    return f"{int(bus)}-" + ".".join(str(int(p)) for p in ports)


def _read_strings(dev: Any) -> tuple[dict[str, str | None], str | None]:
    """(manufacturer/product/serial, problem or None)."""
    import usb.core  # noqa: PLC0415 - optional at run time

    out: dict[str, str | None] = {"manufacturer": None, "product": None, "serial": None}
    for key, attr, index in (("manufacturer", "manufacturer", dev.iManufacturer),
                             ("product", "product", dev.iProduct),
                             ("serial", "serial_number", dev.iSerialNumber)):
        if not index:
            continue
        try:
            value = getattr(dev, attr)
        except (ValueError, usb.core.USBError, NotImplementedError) as exc:
            # pyusb turns "cannot open the device" into an empty LANGID table → ValueError
            if isinstance(exc, ValueError) or getattr(exc, "errno", None) in (errno_mod.EACCES, errno_mod.EPERM):
                return out, "permission denied"
            log.debug("%04x:%04x: cannot read string %d: %s", dev.idVendor, dev.idProduct, index, exc)
            continue  # a device with a broken string descriptor: the others may still be readable
        out[key] = value.strip() if isinstance(value, str) else value
    return out, None


def _discover_pyusb(backend: Any) -> tuple[list[UsbCamera], list[str], dict[str, str]]:
    """Cameras seen by pyusb, problems, and port path → why its strings were unreadable."""
    try:
        import usb.core  # noqa: PLC0415
    except ImportError:
        return [], ["pyusb is not installed: USB identities come from sysfs only; fix: pip install pyusb"], {}
    try:
        everything = list(usb.core.find(find_all=True, backend=backend))
    except usb.core.NoBackendError:
        return [], [f"no libusb found: USB identities come from sysfs only; {_FIX_LIBUSB}"], {}
    except (usb.core.USBError, OSError) as exc:
        return [], [f"cannot enumerate USB devices ({exc}); {_FIX_PERMISSION}"], {}
    if not everything:
        return [], ["libusb sees no USB devices at all: in a container or VM, pass the USB bus through "
                    "(e.g. docker run --device /dev/bus/usb --device /dev/video0)"], {}
    devices = [d for d in everything if _is_video_device(d)]
    cams, problems, unreadable = [], [], {}
    for dev in devices:
        try:
            ports = dev.port_numbers
        except Exception:  # noqa: BLE001 - some backends cannot tell
            ports = None
        port = _port_path(dev.bus, ports)
        strings, why = _read_strings(dev)
        if why is not None:
            unreadable[port or f"{dev.idVendor:04x}:{dev.idProduct:04x}"] = why
        cams.append(UsbCamera(
            vendor_id=int(dev.idVendor), product_id=int(dev.idProduct), bus=dev.bus, port_path=port,
            sources=("pyusb",), **strings,
        ))
    return cams, problems, unreadable


# --- sysfs --------------------------------------------------------------------------------


def _read(p: Path) -> str | None:
    try:
        return p.read_text(encoding="utf-8", errors="replace").strip() or None
    except OSError:
        return None


def _hex(p: Path) -> int | None:
    s = _read(p)
    try:
        return int(s, 16) if s else None
    except ValueError:
        return None


def _usb_device_dir(path: Path) -> Path | None:
    """The USB device directory (has idVendor) at or above a sysfs path."""
    for d in (path, *path.parents):
        if (d / "idVendor").exists():
            return d
        if d.name.startswith("usb") or d == d.parent:
            break
    return None


def _is_capture_node(node: Path, dev_root: Path) -> bool:
    """Capture node, not a UVC metadata node: V4L2 device caps if the node opens, else sysfs ``index`` 0."""
    caps = _v4l2_device_caps(dev_root / node.name)
    if caps is not None:
        return bool(caps & 0x1) and not caps & 0x00800000  # VIDEO_CAPTURE, not META_CAPTURE
    return _read(node / "index") in (None, "0")


def _v4l2_device_caps(dev_node: Path) -> int | None:
    """``device_caps`` of VIDIOC_QUERYCAP, or ``None`` when the node cannot be opened/queried."""
    try:
        import fcntl  # noqa: PLC0415 - POSIX only

        fd = os.open(dev_node, os.O_RDONLY | os.O_NONBLOCK)
    except (ImportError, OSError):
        return None
    try:
        buf = bytearray(104)  # struct v4l2_capability
        fcntl.ioctl(fd, 0x80685600, buf)  # VIDIOC_QUERYCAP
        caps = int.from_bytes(buf[84:88], "little")
        device_caps = int.from_bytes(buf[88:92], "little")
        return device_caps if caps & 0x80000000 else caps  # V4L2_CAP_DEVICE_CAPS
    except OSError:
        return None
    finally:
        os.close(fd)


def capture_nodes(*, sysfs: str | Path = "/sys", dev_root: str | Path = "/dev") -> list[str]:
    """Every V4L2 capture node (``/dev/videoN``, USB or not), metadata nodes skipped, in number order."""
    v4l = Path(sysfs) / "class" / "video4linux"
    try:
        nodes = sorted((p for p in v4l.iterdir() if p.name.startswith("video")), key=lambda p: (len(p.name), p.name))
    except OSError:  # no sysfs: every /dev/video node that is not known to be metadata-only
        out = []
        for p in sorted(Path(dev_root).glob("video[0-9]*"), key=lambda p: (len(p.name), p.name)):
            caps = _v4l2_device_caps(p)
            if caps is None or (caps & 0x1 and not caps & 0x00800000):
                out.append(str(p))
        return out
    return [str(Path(dev_root) / n.name) for n in nodes if _is_capture_node(n, Path(dev_root))]


def _discover_sysfs(sysfs: Path, dev_root: Path) -> list[UsbCamera]:
    """USB cameras with their /dev/video capture nodes, from ``<sysfs>/class/video4linux``."""
    v4l = sysfs / "class" / "video4linux"
    by_dir: dict[Path, list[str]] = {}
    try:
        nodes = sorted(v4l.iterdir(), key=lambda p: (len(p.name), p.name))
    except OSError:
        return []
    for node in nodes:
        try:
            target = (node / "device").resolve(strict=True)
        except OSError:
            continue
        usb_dir = _usb_device_dir(target)
        if usb_dir is None:  # not a USB camera (e.g. a PCI capture card, vivid)
            continue
        nodes_of = by_dir.setdefault(usb_dir, [])
        if _is_capture_node(node, dev_root):
            nodes_of.append(str(dev_root / node.name))
    cams = []
    for d, video in by_dir.items():
        vid, pid = _hex(d / "idVendor"), _hex(d / "idProduct")
        if vid is None or pid is None:
            continue
        bus = _read(d / "busnum")
        cams.append(UsbCamera(
            vendor_id=vid, product_id=pid, manufacturer=_read(d / "manufacturer"), product=_read(d / "product"),
            serial=_read(d / "serial"), bus=int(bus) if bus and bus.isdigit() else None,
            port_path=d.name if "-" in d.name else None, video_nodes=tuple(video), sources=("sysfs",),
        ))
    return cams


# --- merge ---------------------------------------------------------------------------------


def _merge(a: UsbCamera, b: UsbCamera) -> UsbCamera:
    """``a`` (pyusb) completed by ``b`` (sysfs)."""
    return replace(
        a,
        manufacturer=a.manufacturer or b.manufacturer, product=a.product or b.product,
        serial=a.serial or b.serial, bus=a.bus if a.bus is not None else b.bus,
        video_nodes=a.video_nodes or b.video_nodes, sources=a.sources + b.sources,
    )


def discover(
    *, backend: Any = None, sysfs: str | Path | None = "/sys", dev_root: str | Path = "/dev", use_pyusb: bool = True
) -> Discovery:
    """Every USB camera attached, with identity, port and capture nodes; never raises for a missing library or permission.

    :param backend: a pyusb backend (``usb.backend.IBackend``); ``None`` lets pyusb pick libusb.
    :param sysfs: the sysfs mount (``None`` to skip it; a tmp tree in tests).
    :param dev_root: where device nodes live (``/dev``).
    :param use_pyusb: ``False`` to use sysfs alone.
    """
    problems: list[str] = []
    pycams: list[UsbCamera] = []
    unreadable: dict[str, str] = {}
    if use_pyusb:
        pycams, p, unreadable = _discover_pyusb(backend)
        problems += p
    syscams = _discover_sysfs(Path(sysfs), Path(dev_root)) if sysfs is not None else []
    by_port = {c.port_path: c for c in syscams if c.port_path}
    merged: list[UsbCamera] = []
    used: set[str] = set()
    for c in pycams:
        s = by_port.get(c.port_path) if c.port_path else None
        if s is not None and (s.vendor_id, s.product_id) == (c.vendor_id, c.product_id):
            merged.append(_merge(c, s))
            used.add(c.port_path)  # type: ignore[arg-type]
        else:
            merged.append(c)
    merged += [c for c in syscams if c.port_path not in used]
    for c in merged:
        key = c.port_path or f"{c.vendor_id:04x}:{c.product_id:04x}"
        if key in unreadable and c.serial is None:
            problems.append(f"{c.label} at {key}: cannot read its USB strings ({unreadable[key]}), "
                            f"so its serial number is unknown; {_FIX_PERMISSION}")
        elif c.serial is None and c.port_path:
            problems.append(f"{c.label} at {c.port_path} has no serial number: its id {c.device_id} follows the USB "
                            "port; keep it plugged into the same port (or recalibrate after moving it)")
        elif c.device_id is None:
            problems.append(f"{c.label}: neither serial number nor port path known, so it has no stable id")
    merged.sort(key=lambda c: (c.port_path or "", c.vendor_id, c.product_id))
    return Discovery(cameras=tuple(merged), problems=tuple(problems))


def find_camera(device_id: str, discovery: Discovery) -> UsbCamera | None:
    """The camera with this stable id (or whose port path or serial matches it), if attached."""
    for c in discovery.cameras:
        if c.device_id == device_id:
            return c
    for c in discovery.cameras:  # a port id for a camera whose serial has since become readable
        port = stable_id(c.vendor_id, c.product_id, None, c.port_path)
        if port == device_id:
            return c
    return None


# --- hot-plug --------------------------------------------------------------------------------


@dataclass
class UsbWatcher:
    """Polls :func:`discover` and reports cameras plugged in or pulled out, as pad events.

    Use as a context manager to poll on a background thread every
    ``interval_s`` seconds, or call :meth:`poll` yourself. :meth:`pop_events`
    returns (and clears) the events since the last call; the first poll
    reports every camera already attached as connected. Events name the
    camera by its stable id (or label if it has none) and carry
    ``t = time.perf_counter()``.
    """

    interval_s: float = 2.0
    discover_fn: Callable[[], Discovery] = field(default=discover)
    _known: dict[str, UsbCamera] = field(default_factory=dict, init=False)
    _events: list = field(default_factory=list, init=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, init=False)
    _stop: threading.Event = field(default_factory=threading.Event, init=False)
    _thread: threading.Thread | None = field(default=None, init=False)

    @property
    def cameras(self) -> tuple[UsbCamera, ...]:
        with self._lock:
            return tuple(self._known.values())

    def poll(self) -> list:
        """Discover once; the events this poll caused (also queued for :meth:`pop_events`)."""
        found = {c.device_id or c.label: c for c in self.discover_fn().cameras}
        now = time.perf_counter()
        with self._lock:
            new = [CameraConnectedEvent(t=now, camera=k) for k in found if k not in self._known]
            gone = [CameraLostEvent(t=now, camera=k, reason="unplugged") for k in self._known if k not in found]
            self._known = found
            self._events += gone + new
        return gone + new

    def pop_events(self) -> list:
        with self._lock:
            out, self._events = self._events, []
        return out

    def start(self) -> "UsbWatcher":
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="bodypad-usb-watch", daemon=True)
            self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.poll()
            except Exception:  # noqa: BLE001 - discovery must never kill the watcher
                log.exception("USB discovery failed; will retry")
            self._stop.wait(self.interval_s)

    def close(self) -> None:
        """Stop the polling thread and join it. Idempotent."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def __enter__(self) -> "UsbWatcher":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
