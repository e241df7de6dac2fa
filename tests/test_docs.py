"""The documentation holds together: every relative link in the user-facing Markdown resolves to
a file of the repository (and, where it names an anchor in a Markdown file, to one of its
headings, slugged as GitHub slugs them), and the README stays a guide of a few screens.

Pure file reads: no import of spotgrasp, no simulation.
"""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parents[1]
README_MAX_LINES = 300

_FENCE = re.compile(r"^\s*(```|~~~)")
_INLINE_CODE = re.compile(r"(`+)(?:(?!\1).)+?\1")
# [text](target) and ![alt](target); the target may carry a "title" after a space.
_MD_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_IMG_SRC = re.compile(r"<img\b[^>]*\bsrc\s*=\s*[\"']([^\"']+)[\"']", re.IGNORECASE)
_HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
_EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:", re.IGNORECASE)  # http:, https:, mailto:, ...


def _documents() -> list[Path]:
    """README.md, docs/*.md, datasets/README.md and every README.md under bench/."""
    docs = [ROOT / "README.md", ROOT / "datasets" / "README.md"]
    docs += sorted((ROOT / "docs").glob("*.md"))
    docs += sorted((ROOT / "bench").glob("**/README.md"))
    return [d for d in docs if d.is_file()]


def _prose_lines(text: str) -> list[tuple[int, str]]:
    """(line number, line) outside fenced code blocks, inline code spans blanked out."""
    lines, fenced = [], False
    for number, line in enumerate(text.splitlines(), start=1):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            lines.append((number, _INLINE_CODE.sub("", line)))
    return lines


def _links(path: Path) -> list[tuple[int, str]]:
    """Every link target in a Markdown file, with its line number."""
    found = []
    for number, line in _prose_lines(path.read_text(encoding="utf-8")):
        for pattern in (_MD_LINK, _IMG_SRC):
            found += [(number, m.group(1)) for m in pattern.finditer(line)]
    return found


def github_slug(heading: str) -> str:
    """The anchor GitHub gives a heading: its rendered text lowercased, everything but letters,
    digits, marks, '_', '-' and spaces dropped, each space a '-'."""
    text = re.sub(r"!?\[((?:[^\[\]]|\[[^\]]*\])*)\]\([^)]*\)", r"\1", heading)  # links -> text
    text = re.sub(r"<[^>]+>", "", text)  # inline HTML tags
    text = text.replace("`", "")
    text = re.sub(r"(\*+|(?<!\w)_+|_+(?!\w))", "", text)  # emphasis markers, not snake_case
    kept = []
    for char in text.strip().lower():
        category = unicodedata.category(char)
        if char in "-_ " or category[0] in "LNM":
            kept.append(char)
    return "".join(kept).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """Every heading anchor of a Markdown file, duplicates numbered as GitHub numbers them."""
    seen: dict[str, int] = {}
    result: set[str] = set()
    text = path.read_text(encoding="utf-8")
    fenced = False
    for line in text.splitlines():
        if _FENCE.match(line):
            fenced = not fenced
            continue
        match = None if fenced else _HEADING.match(line)
        if not match:
            continue
        slug = github_slug(match.group(2))
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        result.add(slug if count == 0 else f"{slug}-{count}")
    return result


def _broken(document: Path) -> list[str]:
    problems = []
    for number, target in _links(document):
        if _EXTERNAL.match(target):
            continue
        file_part, _, anchor = target.partition("#")
        resolved = (document.parent / unquote(file_part)).resolve() if file_part else document
        where = f"{document.relative_to(ROOT)}:{number}: {target}"
        if not resolved.exists():
            problems.append(f"{where}: no such file")
        elif anchor and resolved.suffix == ".md" and unquote(anchor) not in anchors(resolved):
            problems.append(f"{where}: no heading with anchor #{anchor}")
    return problems


def test_documents_exist():
    names = {p.relative_to(ROOT).as_posix() for p in _documents()}
    assert {"README.md", "docs/README.md", "datasets/README.md"} <= names


@pytest.mark.parametrize("document", _documents(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_relative_links_resolve(document: Path):
    assert _broken(document) == []


def test_readme_is_a_guide_of_a_few_screens():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines"


@pytest.mark.parametrize(
    ("heading", "slug"),
    [
        ("Set up and run", "set-up-and-run"),
        (
            "Sealed benchmark (test seed, everything on, one executor)",
            "sealed-benchmark-test-seed-everything-on-one-executor",
        ),
        ("`spotgrasp bench` and `--resume`", "spotgrasp-bench-and---resume"),
        ("Spot through its SDK", "spot-through-its-sdk"),
        ("Among other objects: the planning scene", "among-other-objects-the-planning-scene"),
        ("The `noise` key: base_tracking", "the-noise-key-base_tracking"),
        ("**Bold** and [a link](x.md)", "bold-and-a-link"),
        ("Ünïcode façade", "ünïcode-façade"),
    ],
)
def test_github_slug(heading: str, slug: str):
    assert github_slug(heading) == slug


def test_duplicate_headings_are_numbered(tmp_path: Path):
    page = tmp_path / "page.md"
    page.write_text("# Results\n\n## Results\n\n```\n# not a heading\n```\n### Results\n")
    assert anchors(page) == {"results", "results-1", "results-2"}
