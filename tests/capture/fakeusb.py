"""A pyusb test backend presenting descriptor data of real USB cameras, and a fake sysfs tree.

:class:`FakeUsbBackend` implements ``usb.backend.IBackend`` (what pyusb's
``usb.core.find(backend=...)`` talks to) over :class:`FakeDevice` records;
string descriptors are served through ``ctrl_transfer`` exactly as a device
would (descriptor 0 = LANGID table, UTF-16-LE strings), and a device marked
``denied`` fails ``open_device`` with EACCES like a node without permission.
"""

from __future__ import annotations

import errno
import os
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import usb.backend
import usb.core


@dataclass
class FakeInterface:
    number: int
    cls: int
    subclass: int = 0
    alts: int = 1


@dataclass
class FakeDevice:
    vendor: int
    product: int
    dev_class: int
    strings: dict[int, str] = field(default_factory=dict)  # index → text
    i_manufacturer: int = 0
    i_product: int = 0
    i_serial: int = 0
    interfaces: list[FakeInterface] = field(default_factory=list)
    bus: int = 1
    ports: tuple[int, ...] = (1,)
    denied: bool = False
    dev_subclass: int = 0
    dev_protocol: int = 0


def c920(ports=(2,), bus=1, serial="A1B2C3D4", denied=False):
    """Logitech HD Pro Webcam C920: class 0xEF/02/01 (IAD), video control+streaming, audio; has a serial."""
    return FakeDevice(0x046D, 0x082D, 0xEF, dev_subclass=2, dev_protocol=1,
                      strings={1: serial, 2: "HD Pro Webcam C920"}, i_product=2, i_serial=1 if serial else 0,
                      interfaces=[FakeInterface(0, 0x0E, 1), FakeInterface(1, 0x0E, 2, alts=11),
                                  FakeInterface(2, 0x01, 1), FakeInterface(3, 0x01, 2, alts=4)],
                      bus=bus, ports=ports, denied=denied)


def lifecam(ports=(3, 2), bus=1):
    """Microsoft LifeCam HD-3000: class 0xEF (IAD), no serial number (iSerialNumber = 0)."""
    return FakeDevice(0x045E, 0x0810, 0xEF, dev_subclass=2, dev_protocol=1,
                      strings={1: "Microsoft", 2: "Microsoft\u00ae LifeCam HD-3000"}, i_manufacturer=1, i_product=2,
                      interfaces=[FakeInterface(0, 0x0E, 1), FakeInterface(1, 0x0E, 2, alts=8),
                                  FakeInterface(2, 0x01, 1), FakeInterface(3, 0x01, 2, alts=2)],
                      bus=bus, ports=ports)


def microdia(ports=(1,), bus=2, denied=True):
    """A cheap camera with class 0x0E on the device itself, whose strings this user cannot read."""
    return FakeDevice(0x0C45, 0x6340, 0x0E, strings={1: "Sonix", 2: "USB 2.0 Camera", 3: "SN0001"},
                      i_manufacturer=1, i_product=2, i_serial=3,
                      interfaces=[FakeInterface(0, 0x0E, 1), FakeInterface(1, 0x0E, 2, alts=6)],
                      bus=bus, ports=ports, denied=denied)


def keyboard():
    return FakeDevice(0x046D, 0xC31C, 0x00, strings={1: "Logitech", 2: "USB Keyboard"}, i_manufacturer=1,
                      i_product=2, interfaces=[FakeInterface(0, 0x03, 1), FakeInterface(1, 0x03, 0)], ports=(4,))


def hub():
    return FakeDevice(0x1D6B, 0x0002, 0x09, interfaces=[FakeInterface(0, 0x09, 0)], ports=(), bus=1)


class FakeUsbBackend(usb.backend.IBackend):
    """pyusb backend over :class:`FakeDevice` records; ``devices`` may be changed between finds (hot-plug)."""

    def __init__(self, devices):
        super().__init__()
        self.devices = list(devices)

    def enumerate_devices(self):
        return iter(list(self.devices))

    def get_parent(self, dev):
        return None

    def get_device_descriptor(self, dev):
        return SimpleNamespace(
            bLength=18, bDescriptorType=1, bcdUSB=0x0200, bDeviceClass=dev.dev_class,
            bDeviceSubClass=dev.dev_subclass, bDeviceProtocol=dev.dev_protocol, bMaxPacketSize0=64,
            idVendor=dev.vendor, idProduct=dev.product, bcdDevice=0x0011, iManufacturer=dev.i_manufacturer,
            iProduct=dev.i_product, iSerialNumber=dev.i_serial, bNumConfigurations=1,
            address=len(dev.ports) + 3, bus=dev.bus, port_number=dev.ports[-1] if dev.ports else None,
            port_numbers=dev.ports or None, speed=3,
        )

    def get_configuration_descriptor(self, dev, config):
        if config != 0:
            raise IndexError(config)
        return SimpleNamespace(bLength=9, bDescriptorType=2, wTotalLength=0, bNumInterfaces=len(dev.interfaces),
                               bConfigurationValue=1, iConfiguration=0, bmAttributes=0x80, bMaxPower=250,
                               extra_descriptors=[])

    def get_interface_descriptor(self, dev, intf, alt, config):
        if config != 0 or intf >= len(dev.interfaces) or alt >= dev.interfaces[intf].alts:
            raise IndexError((intf, alt))
        i = dev.interfaces[intf]
        return SimpleNamespace(bLength=9, bDescriptorType=4, bInterfaceNumber=i.number, bAlternateSetting=alt,
                               bNumEndpoints=0, bInterfaceClass=i.cls, bInterfaceSubClass=i.subclass,
                               bInterfaceProtocol=0, iInterface=0, extra_descriptors=[])

    def open_device(self, dev):
        if dev.denied:
            raise usb.core.USBError("Access denied (insufficient permissions)", error_code=-3, errno=errno.EACCES)
        return dev

    def close_device(self, dev_handle):
        pass

    def ctrl_transfer(self, dev_handle, bmRequestType, bRequest, wValue, wIndex, data, timeout):
        assert bRequest == 0x06 and wValue >> 8 == 3, "only GET_DESCRIPTOR(STRING) is served"
        index = wValue & 0xFF
        if index == 0:
            payload = (0x0409).to_bytes(2, "little")
        elif index in dev_handle.strings:
            payload = dev_handle.strings[index].encode("utf-16-le")
        else:
            raise usb.core.USBError("Pipe error", error_code=-9, errno=errno.EPIPE)
        desc = bytes([2 + len(payload), 3]) + payload
        n = min(len(desc), len(data))
        data[:n] = type(data)(data.typecode, desc[:n])
        return n


def make_sysfs(root: Path, cams) -> Path:
    """A sysfs tree under ``root``: USB device dirs with attributes, v4l nodes linked like the kernel does.

    ``cams``: list of (FakeDevice, serial or None, [(videoN, index), …]).
    Returns the sysfs root to pass as ``discover(sysfs=...)``.
    """
    sysfs = root / "sys"
    devices = sysfs / "devices" / "pci0000:00" / "0000:00:14.0"
    (sysfs / "class" / "video4linux").mkdir(parents=True)
    for dev, serial, nodes in cams:
        port = f"{dev.bus}-" + ".".join(map(str, dev.ports))
        d = devices / f"usb{dev.bus}" / port
        d.mkdir(parents=True)
        (d / "idVendor").write_text(f"{dev.vendor:04x}\n")
        (d / "idProduct").write_text(f"{dev.product:04x}\n")
        (d / "busnum").write_text(f"{dev.bus}\n")
        if serial:
            (d / "serial").write_text(serial + "\n")
        if dev.i_product:
            (d / "product").write_text(dev.strings[dev.i_product] + "\n")
        intf = d / f"{port}:1.0"
        intf.mkdir()
        (intf / "bInterfaceClass").write_text(f"{dev.interfaces[0].cls:02x}\n")
        for name, index in nodes:
            v = intf / "video4linux" / name
            v.mkdir(parents=True)
            (v / "index").write_text(f"{index}\n")
            (v / "name").write_text("camera\n")
            os.symlink(os.path.relpath(intf, v), v / "device")
            os.symlink(os.path.relpath(v, sysfs / "class" / "video4linux"), sysfs / "class" / "video4linux" / name)
    return sysfs
