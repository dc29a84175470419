"""``bodypad track --reference``: a bad reference stops the run before tracking (exit 2, the file named, no
track written); a good one is compared after it, as a table and as JSON (null where nothing was compared)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bodypad.harness.track_metrics import COMPARED

from .helpers import MARKERS, assert_input_error, write_trc


def _args(recording, out, *extra):
    args = ["track", "--calibration", recording.rig, "--out", out, "--quiet", *extra]
    for v in recording.videos:
        args += ["--video", v]
    return args


@pytest.mark.parametrize("case", ["missing", "not_numbers", "other_markers", "axes", "json_alone"])
def test_a_bad_reference_is_exit_2_before_any_tracking(case, tmp_path, cli, recording) -> None:
    ref = tmp_path / "ref.trc"
    markers = {m: np.zeros((3, 3)) for m in MARKERS}
    extra: list[object] = ["--reference", ref]
    names = [str(ref)]
    if case == "not_numbers":
        write_trc(ref, np.arange(3), {m: np.full((3, 3), 0.5) for m in MARKERS})
        ref.write_text(ref.read_text().replace("\t0.5", "\tn/a", 1))   # the first marker cell of the first row
        names += ["line 6", "n/a"]
    elif case == "other_markers":
        del markers["LElbow"]
        write_trc(ref, np.arange(3), markers)
        names += ["LElbow"]
    elif case == "axes":
        write_trc(ref, np.arange(3), markers)
        extra += ["--reference-axes", "0,1,1"]
        names = ["--reference-axes", "0,1,1"]
    elif case == "json_alone":
        extra = ["--reference-json", tmp_path / "m.json"]
        names = ["--reference-json", "--reference"]
    out = tmp_path / "t.jsonl"
    assert_input_error(cli(*_args(recording, out, *extra)), *names)
    assert not out.exists()  # nothing was tracked


def test_a_good_reference_is_compared_after_the_track(tmp_path, cli, recording) -> None:
    ref = tmp_path / "ref.trc"
    write_trc(ref, np.arange(3), {m: np.zeros((3, 3)) for m in MARKERS})
    out, js = tmp_path / "t.jsonl", tmp_path / "sub" / "m.json"
    res = cli(*_args(recording, out, "--reference", ref, "--reference-json", js))
    assert res.rc == 0, res.err
    assert len(out.read_text().splitlines()) == 3
    assert "against the reference" in res.out and "mean of medians" in res.out
    m = json.loads(js.read_text())   # strict JSON: no NaN
    assert m["reference"] == str(ref) and m["frames"] == 3
    assert set(m["per_point_median_m"]) == set(COMPARED)
    if m["tracked"] == 0:   # the tiny recording's flat frames hold no player: nothing is compared
        assert m["mean_of_medians_m"] is None and all(v is None for v in m["per_point_median_m"].values())
