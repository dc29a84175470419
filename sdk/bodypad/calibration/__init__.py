"""Checkerboard calibration: intrinsics per camera, extrinsics from a floor board, reports.

Typical use (the ``bodypad calibrate`` command does exactly this)::

    from bodypad.calibration import Board, calibrate_intrinsics, calibrate_extrinsics, detect_corners
    board = Board(4, 7, 0.06)                      # 4×7 inner corners, 60 mm squares
    intr = calibrate_intrinsics(paths, board, name="cam_01")
    ext = calibrate_extrinsics([intr.camera, ...], [{0: corners_cam0, 1: corners_cam1}], board)
    ext.rig                                        # a Rig in the floor board's world (z up, metres)

See docs/calibration.md.
"""

from bodypad.calibration.board import Board, detect_corners, ordering_is_unique, parse_board
from bodypad.calibration.extrinsics import ExtrinsicsResult, board_pose, calibrate_extrinsics
from bodypad.calibration.intrinsics import IntrinsicsResult, ViewResult, calibrate_from_corners, calibrate_intrinsics

__all__ = [
    "Board", "parse_board", "detect_corners", "ordering_is_unique",
    "calibrate_intrinsics", "calibrate_from_corners", "IntrinsicsResult", "ViewResult",
    "calibrate_extrinsics", "ExtrinsicsResult", "board_pose",
]
