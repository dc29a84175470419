"""`bodypad eval` and `bodypad bench` run end to end and write valid JSON with the convention's keys."""

import json
import math

from bodypad.cli import main


def test_eval_writes_the_convention_keys(tmp_path):
    out = tmp_path / "eval.json"
    assert main(["eval", "--json", str(out), "--subject", "man", "--seconds", "3.2", "--quiet"]) == 0
    r = json.loads(out.read_text())
    for key in ("mpjpe_m", "per_joint_m", "fit_table", "pose_agreement", "commands", "segmentation_iou",
                "tracked_fraction", "frames"):
        assert key in r, key
    assert r["frames"] > 0
    assert set(r["fit_table"]) == {"head", "torso", "upper_arms", "lower_arms", "upper_legs", "lower_legs"}
    for row in r["fit_table"].values():
        assert math.isclose(row["good"] + row["fair"] + row["poor"], 1.0, abs_tol=1e-6)
    assert 0.0 <= r["segmentation_iou"] <= 1.0
    assert "man/session" in r["sequences"]


def test_eval_rejects_an_unknown_subject_with_exit_2(tmp_path, capsys):
    assert main(["eval", "--json", str(tmp_path / "e.json"), "--subject", "robot"]) == 2
    assert "robot" in capsys.readouterr().err


def test_bench_quick_writes_the_performance_keys(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--frames", "12", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["machine"]["cpus"] >= 1
    assert r["render_fps"] > 0
    assert set(r["stages_ms_20mm"]) >= {"segment", "carve", "fit", "interpret"}
    assert r["carve_20mm"]["speedup"] > 1
    assert r["e2e_20mm"]["frames"] > 0 and r["e2e_20mm"]["fps"] > 0
    # the pad's own memory, measured apart from the bench's pre-rendered frames
    mem = r["memory"]
    assert 0 < mem["pad_mb_20mm"] < mem["rss_mb_20mm"] and math.isfinite(mem["growth_mb_20mm"])
    assert mem["growth_sets"] > 0
    assert r["e2e_20mm"]["pipelined"] and r["e2e_20mm"]["cpu_ms_per_set"] > 0


def test_pad_sim_runs_the_pad_on_a_sleeping_pipeline_every_set_lock_step():
    import bodypad.pad
    from bodypad.harness.pad_sim import simulate

    fps, latency_ms, n = simulate(bodypad.pad, 2.0, 1.0, live=False, sets=20)
    assert n == 20 and fps > 0 and latency_ms > 0
