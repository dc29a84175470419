"""Security: grammar and config files are data (never executed, never unpickled); the live view binds
127.0.0.1 by default and serves nothing but its page, frame, stream and events; recordings are atomic
(see test_close.py for the killed-recording case).
"""

from __future__ import annotations

import os
import pickle
import socket
import sys
from pathlib import Path

import pytest

import bodypad
from bodypad.cli import build_parser
from bodypad.errors import BodypadInputError, ConfigError, GrammarError
from bodypad.io.rigfile import load_rig
from bodypad.models.config import load_config
from bodypad.pipeline.grammars import load_grammar_spec
from bodypad.view.server import LiveServer


class _Boom:
    """Unpickling this runs os.system — if anything ever unpickles a file, the marker appears."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def payloads(marker: Path) -> dict[str, bytes]:
    code = f"__import__('os').system('touch {marker}')\n"
    return {
        "python.toml": code.encode(),
        "python.json": code.encode(),
        "python_in_string.toml": f'name = "g"\ncode = "{code.strip()}"\n'.encode(),
        "eval_value.json": ('{"name": "g", "commands": [{"name": "yes", "pattern": "__import__(\'os\').system(\'touch '
                            + str(marker) + '\')"}]}').encode(),
        "pickle.json": pickle.dumps(_Boom(marker)),
        "pickle.toml": pickle.dumps(_Boom(marker), protocol=0),
        "grammar.pkl": pickle.dumps(_Boom(marker)),
        "grammar.py": code.encode(),
    }


@pytest.mark.parametrize("name", sorted(payloads(Path("x"))))
def test_grammar_files_are_data_never_run(name, tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / name
    path.write_bytes(payloads(marker)[name])
    with pytest.raises(GrammarError):
        load_grammar_spec(path)
    with pytest.raises(GrammarError):
        bodypad.open("synthetic://?seconds=1", grammar=str(path))
    assert not marker.exists()


@pytest.mark.parametrize("name", sorted(n for n in payloads(Path("x")) if not n.startswith("eval")))
def test_config_files_are_data_never_run(name, tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / name
    path.write_bytes(payloads(marker)[name])
    try:
        load_config(path)
    except ConfigError:
        pass
    else:
        raise AssertionError("a file of code or a pickle loaded as a config")
    assert not marker.exists()


def test_yaml_rig_tags_are_not_constructed(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / "rig.yml"
    path.write_text(f"%YAML:1.0\n---\ncamera_matrix: !!python/object/apply:os.system ['touch {marker}']\n")
    with pytest.raises(BodypadInputError):
        load_rig(path)
    assert not marker.exists()


def test_grammar_names_are_not_imported(tmp_path, monkeypatch):
    """A grammar *name* is looked up among registered plugins, never imported as a module."""
    (tmp_path / "evilgrammar.py").write_text(f"open({str(tmp_path / 'ran')!r}, 'w').close()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(GrammarError, match="no grammar named"):
        bodypad.open("synthetic://?seconds=1", grammar="evilgrammar")
    assert not (tmp_path / "ran").exists() and "evilgrammar" not in sys.modules


# --- the live view ------------------------------------------------------------------------------


def _get(port: int, raw_path: str, method: str = "GET") -> tuple[int, bytes]:
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(f"{method} {raw_path} HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n".encode())
        data = b""
        while chunk := s.recv(65536):
            data += chunk
            if method == "GET" and raw_path.startswith("/stream") and len(data) > 100:
                break
    status = int(data.split(b" ", 2)[1])
    return status, data


def test_live_view_binds_loopback_by_default():
    with LiveServer(port=0) as server:
        assert server._httpd.server_address[0] == "127.0.0.1"
        assert server.url.startswith("http://127.0.0.1:")
    assert build_parser().parse_args(["demo"]).host == "127.0.0.1"


@pytest.mark.parametrize("path", ["/../../etc/passwd", "/..%2f..%2fetc%2fpasswd", "/%2e%2e/%2e%2e/etc/passwd",
                                  "//etc/passwd", "/index.html/../../../etc/passwd", "/stream.mjpg/../../etc/passwd",
                                  "/etc/passwd", "/server.py", "/.git/config", "/favicon.ico"])
def test_live_view_serves_nothing_outside_its_routes(path):
    with LiveServer(port=0) as server:
        status, body = _get(server.port, path)
    assert status == 404
    assert b"root:" not in body and b"[core]" not in body


def test_live_view_serves_its_page_and_rejects_other_methods():
    with LiveServer(port=0) as server:
        status, body = _get(server.port, "/")
        assert status == 200 and b"<html" in body.lower()
        for method in ("POST", "PUT", "DELETE"):
            assert _get(server.port, "/", method)[0] in (405, 501)
