"""The Pose2Sim demo clip for segmentation checks: frames, cameras, reference joints, body masks.

A tiny calibration reader on purpose (the TOML beside the Qualisys file, with
the Qualisys file's undivided distortion coefficients, which a checkerboard
fit says are the physical ones); the rig importers are tested elsewhere.
"""

from __future__ import annotations

import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np

from bodypad.camera import Camera
from bodypad.harness.seg_metrics import body_mask, in_frame, joint_hits
from bodypad.models.camera import CameraSpec, Rig

#: TRC marker names of the Pose2Sim demo, in column order.
TRC_NAMES = ("RHip", "RKnee", "RAnkle", "RBigToe", "RSmallToe", "RHeel", "LHip", "LKnee", "LAnkle", "LBigToe",
             "LSmallToe", "LHeel", "Neck", "Head", "Nose", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow",
             "LWrist")
#: Bones of the reference body: (from, to, radius at from m, radius at to m).
BODY = [("Neck", "Head", 0.07, 0.09), ("Head", "Nose", 0.09, 0.05), ("RShoulder", "LShoulder", 0.06, 0.06),
        ("RHip", "LHip", 0.08, 0.08), ("Neck", "RHip", 0.10, 0.08), ("Neck", "LHip", 0.10, 0.08),
        ("RShoulder", "RHip", 0.06, 0.08), ("LShoulder", "LHip", 0.06, 0.08),
        ("RShoulder", "RElbow", 0.05, 0.04), ("RElbow", "RWrist", 0.04, 0.03),
        ("LShoulder", "LElbow", 0.05, 0.04), ("LElbow", "LWrist", 0.04, 0.03),
        ("RHip", "RKnee", 0.08, 0.055), ("RKnee", "RAnkle", 0.055, 0.04), ("RAnkle", "RBigToe", 0.04, 0.03),
        ("RHeel", "RSmallToe", 0.03, 0.03),
        ("LHip", "LKnee", 0.08, 0.055), ("LKnee", "LAnkle", 0.055, 0.04), ("LAnkle", "LBigToe", 0.04, 0.03),
        ("LHeel", "LSmallToe", 0.03, 0.03)]


def load_rig(demo: Path) -> Rig:
    """The demo's rig: TOML intrinsics/extrinsics with the Qualisys file's undivided distortions."""
    toml = tomllib.loads((demo / "calibration" / "Calib_qualisys.toml").read_text())
    qca = ET.parse(demo / "calibration" / "Calib.qca.txt").getroot()
    dists = []
    for cam in qca.iter("camera"):
        i = cam.find("intrinsic").attrib  # type: ignore[union-attr]
        dists.append([float(i["radialDistortion1"]), float(i["radialDistortion2"]),
                      float(i["tangentalDistortion1"]), float(i["tangentalDistortion2"])])
    specs = []
    for k, (name, sec) in enumerate((n, s) for n, s in toml.items() if n.startswith("cam")):
        specs.append(CameraSpec(name=sec["name"], size=sec["size"], matrix=sec["matrix"], distortions=dists[k],
                                rotation=sec["rotation"], translation=sec["translation"]))
    return Rig(cameras=specs)


def load_frames(demo: Path, *, step: int = 1) -> list[list[np.ndarray]]:
    """Frame sets (one BGR image per camera) of the clip, every ``step``-th frame."""
    caps = [cv2.VideoCapture(str(demo / "videos" / f"cam0{c}.mp4")) for c in range(1, 5)]
    out: list[list[np.ndarray]] = []
    i = 0
    while True:
        fs = []
        for cap in caps:
            ok, img = cap.read()
            if not ok:
                return out
            fs.append(img)
        if i % step == 0:
            out.append(fs)
        i += 1


def load_reference(demo: Path) -> np.ndarray:
    """(F, 21, 3) reference points, metres, in the calibration's world (trc columns [Z, X, Y]); row 0 = video frame 0."""
    trc = next((demo / "reference").glob("*.trc"))
    rows = [ln.split("\t") for ln in trc.read_text().splitlines()[5:] if ln.strip()]
    data = np.array([[float(x) for x in r[2:2 + 3 * len(TRC_NAMES)]] for r in rows]).reshape(len(rows), -1, 3)
    return data[:, :, [2, 0, 1]]


def reference_body(camera: Camera, points: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(H, W) bool: the reference skeleton's projected body (capsules of BODY's radii) in one view."""
    uv, z = camera.project(points, return_depth=True)
    f = float(camera.K[0, 0])
    segs = []
    for a, b, ra, rb in BODY:
        ia, ib = TRC_NAMES.index(a), TRC_NAMES.index(b)
        segs.append((uv[ia], uv[ib], f * ra / z[ia], f * rb / z[ib]))
    return body_mask(size, segs)


def recording_masks(frames: list[list[np.ndarray]], rig: Rig, ids: list[int], *, step: int = 4,
                    passes: int = 1) -> list[list[np.ndarray]]:
    """Masks of frames ``ids`` as ``bodypad track`` makes them (no clean plate; see bodypad.pipeline.recording).

    The background from every ``step``-th frame, re-estimated ``passes`` times
    outside the player's hull; per frame, the masks made to agree with the
    player's part of the hull.
    """
    from bodypad.camera import CameraGroup
    from bodypad.io.rigfile import adapt_rig
    from bodypad.models.config.carve import CarveConfig
    from bodypad.models.config.segment import SegmentConfig
    from bodypad.pipeline.carve import Carver, default_grid
    from bodypad.pipeline.recording import RecordingSegmenter, RecordingStages, prime_from_clip

    rig = adapt_rig(rig, [(f.shape[1], f.shape[0]) for f in frames[0]])
    cams = CameraGroup.from_rig(rig)
    carver = Carver(cams, default_grid(rig, CarveConfig()), CarveConfig())
    seg = RecordingSegmenter(rig, SegmentConfig.for_recording())
    prime_from_clip(seg, carver, cams, frames[::step], passes=passes)
    stages = RecordingStages(carver, cams, shadow=seg.config.shadow)
    out = []
    for i in ids:
        m = seg.apply(frames[i])
        out.append(stages(m, [seg.last_shadow(c) for c in range(len(m))])[0])  # with the cross-view check
    return out


def score(masks_per_frame: list[list[np.ndarray]], rig: Rig, ref: np.ndarray, frames: list[int]) -> dict:
    """Joint-inside fraction and mask / reference-body area ratio over (frame, view) pairs."""
    cams = [Camera.from_spec(c) for c in rig.cameras]
    hits, total, ratios = 0, 0, []
    per_view = np.zeros((len(cams), 2))
    for k, fi in enumerate(frames):
        for v, cam in enumerate(cams):
            m = masks_per_frame[k][v]
            h, w = m.shape
            uv = cam.project(ref[fi])
            vis = in_frame(uv, (w, h))
            hit = joint_hits(m, uv)[vis]
            hits += int(hit.sum())
            total += int(vis.sum())
            per_view[v] += (hit.sum(), vis.sum())
            ratios.append(np.count_nonzero(m) / max(1, np.count_nonzero(reference_body(cam, ref[fi], (w, h)))))
    return {"joints_inside": hits / max(total, 1), "area_ratio_mean": float(np.mean(ratios)),
            "area_ratio_max": float(np.max(ratios)), "per_view_inside": (per_view[:, 0] / per_view[:, 1]).tolist()}


def overlay_sheet(frames: list[list[np.ndarray]], masks: list[list[np.ndarray]], rig: Rig, ref: np.ndarray | None,
                  frame_ids: list[int], *, height: int = 480) -> np.ndarray:
    """Picture: rows = views, columns = frames; mask tinted, outline drawn, reference joints (green in, red out)."""
    cams = [Camera.from_spec(c) for c in rig.cameras]
    rows = []
    for v, cam in enumerate(cams):
        tiles = []
        for k, fi in enumerate(frame_ids):
            img, m = frames[k][v], masks[k][v]
            h, w = m.shape
            s = height / h
            tile = cv2.resize(img, (int(round(w * s)), height), interpolation=cv2.INTER_AREA)
            ms = cv2.resize(m.astype(np.uint8) * 255, tile.shape[1::-1], interpolation=cv2.INTER_NEAREST) > 0
            tint = tile.copy()
            tint[ms] = (0.45 * tile[ms] + 0.55 * np.array([255, 80, 200])).astype(np.uint8)
            contours, _ = cv2.findContours(ms.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
            cv2.drawContours(tint, contours, -1, (255, 0, 255), 1)
            if ref is not None:
                uv = cam.project(ref[fi])
                inside = joint_hits(m, uv)
                for p, ok in zip(uv, inside):
                    if np.isfinite(p).all():
                        cv2.circle(tint, (int(p[0] * s), int(p[1] * s)), 3, (0, 220, 0) if ok else (0, 0, 255), -1)
            cv2.putText(tint, f"{cam.name} f{fi}", (5, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
            tiles.append(tint)
        rows.append(np.hstack(tiles))
    wmax = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, wmax - r.shape[1]), (0, 0))) for r in rows]
    return np.vstack(rows)
