"""USB discovery against pyusb with a test backend of real UVC descriptors, and a fake sysfs tree."""

from __future__ import annotations

import pytest

from bodypad.capture.usb import UDEV_RULE, UsbWatcher, discover, find_camera, stable_id

from .fakeusb import FakeUsbBackend, c920, hub, keyboard, lifecam, make_sysfs, microdia


def test_pyusb_finds_video_devices_by_device_or_interface_class_and_reads_identity():
    be = FakeUsbBackend([hub(), keyboard(), c920(), lifecam(), microdia(denied=False)])
    d = discover(backend=be, sysfs=None)
    ids = [c.device_id for c in d.cameras]
    assert ids == ["usb:046d:082d:sn:A1B2C3D4", "usb:045e:0810:port:1-3.2", "usb:0c45:6340:sn:SN0001"]
    c920_cam, life, _ = d.cameras
    assert c920_cam.product == "HD Pro Webcam C920" and c920_cam.port_path == "1-2" and c920_cam.bus == 1
    assert life.manufacturer == "Microsoft" and life.serial is None
    (problem,) = d.problems  # the LifeCam has no serial: its id follows the port, and the message says so
    assert "no serial number" in problem and "1-3.2" in problem and "same port" in problem


def test_unreadable_strings_give_a_message_with_the_udev_fix_not_a_crash():
    d = discover(backend=FakeUsbBackend([microdia(denied=True)]), sysfs=None)
    (cam,) = d.cameras
    assert cam.serial is None and cam.product is None
    assert cam.device_id == "usb:0c45:6340:port:2-1"  # still a usable (port) id
    (problem,) = d.problems
    assert "permission denied" in problem and "udev rule" in problem and "70-bodypad-cameras.rules" in problem


def test_no_libusb_is_a_clear_message(monkeypatch):
    import usb.core

    def no_backend(*a, **k):
        raise usb.core.NoBackendError("No backend available")

    monkeypatch.setattr(usb.core, "find", no_backend)
    d = discover(sysfs=None)
    assert d.cameras == ()
    (problem,) = d.problems
    assert "libusb" in problem and "apt-get install libusb-1.0-0" in problem


def test_sysfs_maps_cameras_to_capture_nodes_and_skips_metadata_nodes(tmp_path):
    sysfs = make_sysfs(tmp_path, [
        (c920(), "A1B2C3D4", [("video0", 0), ("video1", 1)]),
        (lifecam(), None, [("video2", 0), ("video3", 1)]),
    ])
    d = discover(sysfs=sysfs, dev_root=tmp_path / "dev", use_pyusb=False)
    by_id = {c.device_id: c for c in d.cameras}
    assert by_id["usb:046d:082d:sn:A1B2C3D4"].video_nodes == (str(tmp_path / "dev" / "video0"),)
    assert by_id["usb:045e:0810:port:1-3.2"].video_nodes == (str(tmp_path / "dev" / "video2"),)


def test_pyusb_and_sysfs_merge_by_port_and_sysfs_recovers_an_unreadable_serial(tmp_path):
    sysfs = make_sysfs(tmp_path, [(microdia(), "SN0001", [("video4", 0), ("video5", 1)]),
                                  (c920(), "A1B2C3D4", [("video0", 0), ("video1", 1)])])
    d = discover(backend=FakeUsbBackend([microdia(denied=True), c920()]), sysfs=sysfs, dev_root=tmp_path / "dev")
    assert len(d.cameras) == 2
    cam = find_camera("usb:0c45:6340:sn:SN0001", d)
    assert cam is not None and cam.sources == ("pyusb", "sysfs") and cam.video_nodes[0].endswith("video4")
    assert d.problems == ()
    # a rig that stored the port id before the serial was readable still finds the camera
    assert find_camera("usb:0c45:6340:port:2-1", d) is cam
    assert find_camera("usb:0c45:6340:sn:OTHER", d) is None


def test_missing_sysfs_is_not_an_error(tmp_path):
    d = discover(sysfs=tmp_path / "nowhere", use_pyusb=False)
    assert d.cameras == () and d.problems == ()


@pytest.mark.parametrize("serial,port,expected", [
    ("A1B2", "1-2", "usb:046d:082d:sn:A1B2"),
    ("  ", "1-2", "usb:046d:082d:port:1-2"),
    ("a b/c", None, "usb:046d:082d:sn:a_b_c"),
    (None, None, None),
])
def test_stable_id(serial, port, expected):
    assert stable_id(0x046D, 0x082D, serial, port) == expected


def test_watcher_reports_hot_plug_by_polling():
    be = FakeUsbBackend([c920()])
    w = UsbWatcher(discover_fn=lambda: discover(backend=be, sysfs=None))
    assert [(e.type, e.camera) for e in w.poll()] == [("camera_connected", "usb:046d:082d:sn:A1B2C3D4")]
    be.devices.append(lifecam())
    assert [(e.type, e.camera) for e in w.poll()] == [("camera_connected", "usb:045e:0810:port:1-3.2")]
    be.devices.pop(0)
    assert [(e.type, e.camera) for e in w.poll()] == [("camera_lost", "usb:046d:082d:sn:A1B2C3D4")]
    assert w.poll() == []
    assert [e.type for e in w.pop_events()] == ["camera_connected", "camera_connected", "camera_lost"]
    assert w.pop_events() == []


def test_watcher_thread_is_joined_on_close():
    be = FakeUsbBackend([c920()])
    with UsbWatcher(interval_s=0.01, discover_fn=lambda: discover(backend=be, sysfs=None)) as w:
        thread = w._thread
        for _ in range(500):
            if w.cameras:
                break
            thread.join(0.01)
        assert w.cameras
    thread.join(timeout=30)
    assert not thread.is_alive()


def test_udev_rule_matches_video_interfaces():
    assert 'ENV{ID_USB_INTERFACES}=="*:0e????:*"' in UDEV_RULE and 'TAG+="uaccess"' in UDEV_RULE


def test_a_broken_string_descriptor_is_skipped_not_taken_for_a_permission_problem():
    cam = c920()
    cam.i_serial = 7  # the device names a string it does not have (the fake answers EPIPE, like real ones)
    d = discover(backend=FakeUsbBackend([cam]), sysfs=None)
    (c,) = d.cameras
    assert c.product == "HD Pro Webcam C920" and c.serial is None
    assert c.device_id == "usb:046d:082d:port:1-2"
    assert all("permission" not in p for p in d.problems)
