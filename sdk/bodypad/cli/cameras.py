"""``bodypad cameras [--json]``: the cameras this machine has — OpenCV-openable devices and USB identities.

For each camera it prints what to put in a rig file's ``device_id`` (the
stable id) and the source URI to open it with. No camera is not an error
(exit 0): it says so, and how to add one (a USB webcam, or a phone as an IP
camera). Problems in the way (no libusb, no permission to read serial
numbers, cameras without serial) are listed with their fix.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cameras", help="list connected cameras (OpenCV devices, USB identities)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--no-open", action="store_true", help="do not open devices with OpenCV (identities only)")
    p.set_defaults(func=run)


def probe_opencv(nodes: "list[str] | list[int]") -> list[dict[str, Any]]:
    """Try to open each capture node (or index) with OpenCV; what it reports (size, fps, pixel format)."""
    import cv2

    from bodypad.capture.live import fourcc_str

    out = []
    for node in nodes:
        cap = cv2.VideoCapture(node, cv2.CAP_V4L2 if sys.platform.startswith("linux") else cv2.CAP_ANY)
        try:
            if not cap.isOpened():
                out.append({"device": node, "opens": False})
                continue
            out.append({"device": node, "opens": True, "width": int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
                        "height": int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)), "fps": float(cap.get(cv2.CAP_PROP_FPS)),
                        "fourcc": fourcc_str(cap.get(cv2.CAP_PROP_FOURCC))})
        finally:
            cap.release()
    return out


def gather(*, open_devices: bool = True, **discover_kw: Any) -> dict[str, Any]:
    """``{"usb": [...], "opencv": [...], "problems": [...]}`` for this machine."""
    from bodypad.capture.usb import capture_nodes, discover

    found = discover(**discover_kw)
    if sys.platform.startswith("linux"):
        nodes: list = capture_nodes(**{k: v for k, v in discover_kw.items() if k in ("sysfs", "dev_root")})
        devices = probe_opencv(nodes) if open_devices else [{"device": n, "opens": None} for n in nodes]
    else:  # no device nodes to list: try the first indices, keep those that open
        devices = [d for d in probe_opencv(list(range(8))) if d["opens"]] if open_devices else []
    by_node = {n: c for c in found.cameras for n in c.video_nodes}
    for d in devices:
        cam = by_node.get(d["device"])
        d["device_id"] = cam.device_id if cam else None
        d["source"] = f"camera://{cam.device_id}" if cam and cam.device_id else f"camera://{d['device']}"
    return {"usb": [c.as_dict() for c in found.cameras], "opencv": devices, "problems": list(found.problems)}


def format_text(result: dict[str, Any]) -> str:
    lines = []
    usb, cv = result["usb"], result["opencv"]
    lines.append("USB cameras: " + ("none found" if not usb else f"{len(usb)}"))
    for c in usb:
        nodes = ", ".join(c["video_nodes"]) or "no /dev/video node"
        lines.append(f"  {c['label']}  port {c['port_path'] or '?'}  serial {c['serial'] or '-'}  ({nodes})")
        lines.append(f"    device_id = \"{c['device_id']}\"")
    lines.append("Video devices OpenCV can open: " + ("none found" if not any(d.get("opens") for d in cv) else ""))
    for d in cv:
        if d.get("opens"):
            lines.append(f"  {d['device']}: {d['width']}x{d['height']} @ {d['fps']:g} fps {d['fourcc']}  "
                         f"-> --source {d['source']}")
        elif d.get("opens") is False:
            lines.append(f"  {d['device']}: does not open (busy, or no permission: see docs/cameras.md)")
    if result["problems"]:
        lines.append("Notes:")
        lines += [f"  - {p}" for p in result["problems"]]
    if not usb and not any(d.get("opens") for d in cv):
        lines.append("No camera found. Plug in a USB webcam (it should appear in `ls /dev/video*`), or use a phone "
                     "as an IP camera: bodypad record --source http://PHONE-IP:8080/video --out session "
                     "(see docs/cameras.md).")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    result = gather(open_devices=not args.no_open)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(format_text(result))
    return 0
