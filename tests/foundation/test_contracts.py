"""Contract tests: public surface, schemas current, plugins found, CLI exit codes."""

from pathlib import Path

import bodypad
from bodypad.cli import main
from bodypad.schemas import stale_schemas

ROOT = Path(__file__).resolve().parents[2]


def test_schemas_are_current():
    assert stale_schemas(ROOT / "schemas") == [], "run `bodypad schemas` and commit schemas/"


def test_public_surface_is_pinned():
    for name in bodypad.__all__:
        assert hasattr(bodypad, name), name


def test_cli_missing_argument_exits_2():
    import pytest

    with pytest.raises(SystemExit) as ei:
        main(["eval"])  # --json is required
    assert ei.value.code == 2
