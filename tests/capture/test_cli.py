"""``bodypad cameras`` and ``bodypad record`` end to end."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from bodypad.cli import COMMANDS, main
from bodypad.cli.cameras import format_text, gather

from .fakeusb import FakeUsbBackend, c920, lifecam, make_sysfs
from .mjpeg_server import MjpegServer, read_stamp, scene_frames

RUN = "import sys; from bodypad.cli import main; sys.exit(main(sys.argv[1:]))"  # the console script, in a fresh process


def test_commands_are_registered():
    assert "cameras" in COMMANDS and "record" in COMMANDS


def test_bodypad_cameras_on_this_machine_exits_0_with_a_clear_result():
    r = subprocess.run([sys.executable, "-c", RUN, "cameras"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("USB cameras: ") and "Video devices OpenCV can open: " in r.stdout
    r = subprocess.run([sys.executable, "-c", RUN, "cameras", "--json"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0
    data = json.loads(r.stdout)
    assert set(data) == {"usb", "opencv", "problems"}


def test_cameras_empty_result_says_how_to_add_one(tmp_path):
    res = gather(backend=FakeUsbBackend([]), sysfs=tmp_path, dev_root=tmp_path)
    assert res["usb"] == [] and res["opencv"] == []
    text = format_text(res)
    assert "USB cameras: none found" in text and "No camera found" in text and "docs/cameras.md" in text


def test_cameras_lists_identities_nodes_and_the_source_to_use(tmp_path):
    sysfs = make_sysfs(tmp_path, [(c920(), "A1B2C3D4", [("video0", 0), ("video1", 1)]),
                                  (lifecam(), None, [("video2", 0), ("video3", 1)])])
    res = gather(open_devices=False, backend=FakeUsbBackend([c920(), lifecam()]), sysfs=sysfs,
                 dev_root=tmp_path / "dev")
    assert [c["device_id"] for c in res["usb"]] == ["usb:046d:082d:sn:A1B2C3D4", "usb:045e:0810:port:1-3.2"]
    assert [d["device"] for d in res["opencv"]] == [str(tmp_path / "dev" / "video0"), str(tmp_path / "dev" / "video2")]
    assert res["opencv"][0]["source"] == "camera://usb:046d:082d:sn:A1B2C3D4"
    text = format_text(res)
    assert 'device_id = "usb:046d:082d:sn:A1B2C3D4"' in text and "no serial number" in text


def test_record_a_phone_stream_then_replay_it(tmp_path, capsys):
    recorded = pytest.importorskip("bodypad_recorded")
    from bodypad.capture.record import session_sources

    with MjpegServer(scene_frames(30), fps=30.0) as server:
        out = tmp_path / "phone"
        code = main(["record", "--source", server.url, "--out", str(out), "--frames", "12"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "recorded 12 frame sets" in printed and "cam_01: 12 frames" in printed
    src = session_sources(out)
    assert src["sets"] == 12
    with recorded.open_recording(src["rig"], src["videos"], sync_tolerance_s=src["sync_tolerance_s"]) as rec:
        sets = list(rec)
        assert rec.rig.cameras[0].device_id == server.url
    stamps = [read_stamp(fs.images[0]) for fs in sets]
    assert len(sets) == 12 and stamps == sorted(stamps) and len(set(stamps)) == 12


def test_record_bad_sources_exit_2_and_no_frames_exits_1_leaving_nothing(tmp_path, capsys):
    assert main(["record", "--source", "webcam", "--out", str(tmp_path / "a")]) == 2
    assert main(["record", "--source", "camera://webcam", "--out", str(tmp_path / "a")]) == 2
    assert main(["record", "--source", "nosuch://x", "--out", str(tmp_path / "a")]) == 2
    assert main(["record", "--source", "camera://0", "--out", str(tmp_path / "a"), "--frames", "0"]) == 2
    err = capsys.readouterr().err
    assert "not a camera" in err and "got webcam" in err and "nosuch" in err
    code = main(["record", "--source", "camera://0?open_timeout_s=0.5&reconnect_s=0.1", "--out", str(tmp_path / "b"),
                 "--first-frame-timeout", "1"])
    assert code == 1
    assert "nothing recorded" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
