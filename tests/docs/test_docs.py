"""The documentation: links resolve, the hooks page is current and complete, the index lists every page."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pluggy
import pytest

from bodypad import hookspecs

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md")) + [ROOT / "README.md"]

_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_HTML = re.compile(r"""<(?:img|a)\s[^>]*?(?:src|href)\s*=\s*["']([^"']+)["']""", re.I)
_FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)


def _gen_hooks():
    spec = importlib.util.spec_from_file_location("gen_hooks", DOCS / "gen_hooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lowercase, punctuation dropped, spaces to dashes."""
    s = re.sub(r"[`*_~]|<[^>]+>", lambda m: "_" if m.group(0) == "_" else "", heading.strip().lower())
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    text = _FENCE.sub("", page.read_text(encoding="utf-8"))
    out: set[str] = set()
    for h in re.findall(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.M):
        base, n = slug(h), 0
        while (base if n == 0 else f"{base}-{n}") in out:
            n += 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def links(page: Path) -> list[str]:
    text = _FENCE.sub("", page.read_text(encoding="utf-8"))
    text = re.sub(r"`[^`\n]*`", "", text)  # inline code is not a link
    return _LINK.findall(text) + _HTML.findall(text)


def test_there_are_pages_and_the_readme_shows_the_view() -> None:
    names = {p.name for p in PAGES}
    assert {"index.md", "quickstart.md", "concepts.md", "plugins.md", "hooks.md", "README.md"} <= names
    assert any(t.startswith("docs/images/") for t in links(ROOT / "README.md"))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_and_image_resolves(page: Path) -> None:
    bad = []
    for target in links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto: — not checked offline
            continue
        path_part, _, frag = target.partition("#")
        dest = page if not path_part else (page.parent / path_part).resolve()
        if not dest.exists():
            bad.append(f"{target}: {dest} does not exist")
            continue
        if not dest.is_relative_to(ROOT):
            bad.append(f"{target}: points outside the repository")
        if frag and dest.suffix == ".md" and frag not in anchors(dest):
            bad.append(f"{target}: no heading #{frag} in {dest.name}")
    assert not bad, f"{page.name}: " + "; ".join(bad)


def test_index_links_every_page() -> None:
    linked = {(DOCS / t.partition("#")[0]).resolve() for t in links(DOCS / "index.md") if not t.startswith("#")}
    missing = [p.name for p in sorted(DOCS.glob("*.md")) if p.name != "index.md" and p.resolve() not in linked]
    assert not missing, f"docs/index.md does not link: {missing}"


def test_every_hook_is_documented_and_the_page_is_current() -> None:
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    specs = sorted(name for name in dir(pm.hook) if name.startswith("bodypad_"))
    assert specs, "no hookspecs found"
    page = (DOCS / "hooks.md").read_text(encoding="utf-8")
    for name in specs:
        doc = getattr(hookspecs, name).__doc__ or ""
        assert doc.strip(), f"hookspec {name} has no docstring"
        assert f"### {name}" in page, f"docs/hooks.md does not document {name}"
        assert doc.strip().splitlines()[0] in page
    gen = _gen_hooks()
    documented = [n for _, hooks in gen.hook_groups() for n, _ in hooks]
    assert sorted(documented) == specs
    assert page == gen.render(), "docs/hooks.md is stale: run python docs/gen_hooks.py"


def test_the_link_checker_catches_what_it_should(tmp_path: Path) -> None:
    page = tmp_path / "p.md"
    page.write_text("# Title here\n[a](missing.md) ![b](images/x.png) `[c](not-a-link.md)`\n"
                    "```\n[d](in-code.md)\n```\n<img src=\"pic.png\">\n", encoding="utf-8")
    assert links(page) == ["missing.md", "images/x.png", "pic.png"]
    assert anchors(page) == {"title-here"}
    assert slug("`bodypad_on_frame`") == "bodypad_on_frame" and slug("Frames, units & time") == "frames-units--time"


@pytest.mark.slow
def test_the_quickstart_snippet_runs_as_written_and_prints_yes_then_exit(tmp_path: Path) -> None:
    # What a newcomer does: copy the quickstart's Python block into first_events.py and run it. Its
    # events come from the pipeline (the synthetic world's images), not from the world's truth.
    import subprocess
    import sys

    text = (DOCS / "quickstart.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```python\n(.*?)^```", text, re.S | re.M)
    assert blocks, "quickstart.md has no python block"
    script = tmp_path / "first_events.py"
    script.write_text(blocks[0], encoding="utf-8")
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    lines = run.stdout.splitlines()
    commands = [ln.split("COMMAND", 1)[1].strip() for ln in lines if "COMMAND" in ln]
    assert commands == ["'yes'", "'exit'"], run.stdout
    assert any(ln.strip().endswith("player_entered") for ln in lines), run.stdout
    assert lines[-1].startswith("frames: 300 |"), run.stdout
