"""Board detection: sub-pixel corners in a camera-independent order, or None."""

import numpy as np
import pytest

from bodypad.calibration.board import Board, detect_corners, ordering_is_unique, parse_board
from bodypad.errors import BodypadInputError
from calib_scene import make_camera, render_board, rot


@pytest.fixture(scope="module")
def cam():
    return make_camera("c", eye=[0, 0, 0], target=[0, 1, 0])


@pytest.mark.parametrize("spin_deg", [0, 90, 180, 270])
@pytest.mark.parametrize("board", [Board(7, 6, 0.04), Board(4, 7, 0.05)])
def test_corners_come_in_the_boards_own_order_however_it_is_turned(cam, board, spin_deg):
    rng = np.random.default_rng(spin_deg)
    centre = np.array([(board.cols - 1) * board.square / 2, (board.rows - 1) * board.square / 2, 0])
    # board facing the camera (its z towards the camera), spun in its own plane
    R_bc = np.diag([1.0, -1.0, -1.0]) @ rot([0, 0, 1], spin_deg) @ rot([1, 0.3, 0], 20)
    t_bc = np.array([0.02, -0.01, 0.7]) - R_bc @ centre
    R_bw, t_bw = cam.R.T @ R_bc, cam.R.T @ (t_bc - cam.t)
    img = render_board(cam, board, R_bw, t_bw, rng=rng)
    truth = cam.project(board.object_points() @ R_bw.T + t_bw)
    found = detect_corners(img, board)
    assert found is not None
    assert np.abs(found - truth).max() < 0.5  # same order, sub-pixel


def test_no_board_gives_none(cam):
    assert detect_corners(np.full((480, 640), 120, np.uint8), Board(7, 6, 0.04)) is None


def test_parse_board_and_its_errors():
    b = parse_board("4x7", 0.06)
    assert (b.cols, b.rows, b.square) == (4, 7, 0.06)
    assert b.object_points()[1].tolist() == [0.06, 0.0, 0.0]  # the first count runs along x
    assert ordering_is_unique(b) and not ordering_is_unique(Board(6, 8, 0.1))
    for text, square in (("4by7", 0.06), ("1x7", 0.06), ("4x7", 0.0), ("4x7", float("nan"))):
        with pytest.raises(BodypadInputError):
            parse_board(text, square)
