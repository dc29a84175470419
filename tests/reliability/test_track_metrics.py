"""``bodypad track --reference``'s measure (bodypad.harness.track_metrics) on .trc files written here."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.errors import BodypadInputError
from bodypad.harness.track_metrics import (COMPARED, TRC_NAMES, check_markers, compare_to_trc, format_comparison,
                                           parse_axes, read_trc)

from .helpers import MARKERS, write_trc

def _reference(n: int = 6, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {m: rng.uniform(-1, 1, (n, 3)) for m in MARKERS}


def test_the_trc_columns_become_the_world_axes_named_and_frame_1_is_frame_0(tmp_path) -> None:
    ref = _reference()
    write_trc(tmp_path / "r.trc", np.arange(6), ref)
    frames, got = read_trc(tmp_path / "r.trc", axes=(2, 0, 1))
    assert frames.tolist() == list(range(6))
    assert np.array_equal(got["LWrist"], ref["LWrist"][:, [2, 0, 1]])
    _, same = read_trc(tmp_path / "r.trc", axes=(0, 1, 2))
    assert np.array_equal(same["RKnee"], ref["RKnee"])


def test_the_comparison_is_each_points_median_distance_over_tracked_frames_and_their_mean(tmp_path) -> None:
    ref = _reference(7)
    write_trc(tmp_path / "r.trc", np.arange(7), ref)
    frames, markers = read_trc(tmp_path / "r.trc", axes=(0, 1, 2))
    offsets = {p: 0.01 * (k + 1) for k, p in enumerate(COMPARED)}   # point p is off by (k+1) cm along x …
    records = []
    for f in range(7):
        joints = {p: (markers[TRC_NAMES[p]][f] + [offsets[p] * (1 + (f in (0, 3))), 0, 0]).tolist() for p in COMPARED}
        records.append({"frame": f, "tracked": f != 5, "joints": joints if f != 5 else {}})
    records.append({"frame": 9, "tracked": True, "joints": records[0]["joints"]})  # no reference row: not counted
    m = compare_to_trc(records, frames, markers)
    # … and twice that in frames 0 and 3 of the six tracked ones with a reference (0, 1, 2, 3, 4, 6): the median is p's offset
    for p in COMPARED:
        assert m["per_point_median_m"][p] == pytest.approx(offsets[p])
    assert m["mean_of_medians_m"] == pytest.approx(np.mean(list(offsets.values())))
    assert (m["frames"], m["tracked"], m["compared_frames"]) == (8, 7, 6)
    table = format_comparison(m)
    assert "left_hand        LWrist" in table and f"{1000 * offsets['left_hand']:6.0f}" in table


def test_a_point_never_compared_leaves_the_mean_undefined_and_the_table_says_so(tmp_path) -> None:
    ref = _reference(3)
    ref["RAnkle"][:] = np.nan  # blank cells
    write_trc(tmp_path / "r.trc", np.arange(3), ref)
    frames, markers = read_trc(tmp_path / "r.trc")
    assert np.isnan(markers["RAnkle"]).all()
    recs = [{"frame": f, "tracked": True, "joints": {p: [0.0, 0.0, 0.0] for p in COMPARED}} for f in range(3)]
    m = compare_to_trc(recs, frames, markers)
    assert np.isnan(m["per_point_median_m"]["right_foot"]) and np.isnan(m["mean_of_medians_m"])
    assert "–" in format_comparison(m)


def test_bad_trc_files_name_the_file_and_what_is_wrong(tmp_path) -> None:
    with pytest.raises(BodypadInputError, match="nope.trc"):
        read_trc(tmp_path / "nope.trc")
    short = tmp_path / "short.trc"
    short.write_text("PathFileType\t4\n", encoding="utf-8")
    with pytest.raises(BodypadInputError, match="too short"):
        read_trc(short)
    ref = _reference(3)
    write_trc(tmp_path / "bad.trc", np.arange(3), ref)
    text = (tmp_path / "bad.trc").read_text().splitlines()
    text[6] = text[6].replace(text[6].split("\t")[4], "abc", 1)  # the second data row
    (tmp_path / "bad.trc").write_text("\n".join(text) + "\n")
    with pytest.raises(BodypadInputError, match=r"line 7.*abc|abc.*line 7"):
        read_trc(tmp_path / "bad.trc")
    for frame in ("nan", "inf", "x1"):   # the frame number itself
        lines = _good(tmp_path).read_text().splitlines()
        lines[5] = frame + lines[5][1:]
        (tmp_path / "f.trc").write_text("\n".join(lines) + "\n")
        with pytest.raises(BodypadInputError, match=rf"line 6.*{frame}"):
            read_trc(tmp_path / "f.trc")
    with pytest.raises(BodypadInputError, match="axes"):
        read_trc(_good(tmp_path), axes=(0, 0, 1))
    with pytest.raises(BodypadInputError, match="--reference-axes"):
        parse_axes("2,0")
    assert parse_axes("2,0,1") == (2, 0, 1)


def _good(tmp_path):
    write_trc(tmp_path / "good.trc", np.arange(3), _reference(3))
    return tmp_path / "good.trc"


def test_a_reference_of_another_marker_set_names_the_markers_it_lacks(tmp_path) -> None:
    ref = _reference(3)
    del ref["LWrist"], ref["RAnkle"]
    write_trc(tmp_path / "r.trc", np.arange(3), ref)
    _, markers = read_trc(tmp_path / "r.trc")
    with pytest.raises(BodypadInputError, match="LWrist, RAnkle"):
        check_markers(markers, tmp_path / "r.trc")
