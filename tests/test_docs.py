"""The README and docs/ stay true: their links, the files they name, the README's commands.

- every relative link (and image) in README.md and docs/*.md points at a file of the repo,
  and a `#anchor` at a heading of that page (GitHub's slugs);
- every `something.py` named in them is a file of the repo (a bare name matches any folder);
- every command in a code block of the README uses only flags that its tool's `--help`
  lists, and a `haptic-guide` command parses with the real argument parser.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from app.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

LINK = re.compile(r"\]\(([^)\s]+)\)")
PY_PATH = re.compile(r"(?<![\w./<-])([A-Za-z_][\w./-]*\.py)(?![\w])")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*$", re.M)
CODE_BLOCK = re.compile(r"^```(?:bash|sh)\n(.*?)^```", re.M | re.S)
SKIPPED_DIRS = {".git", "__pycache__", ".pytest_cache"}


def repo_files() -> list[str]:
    return [
        p.relative_to(ROOT).as_posix()
        for p in ROOT.rglob("*")
        if p.is_file() and not SKIPPED_DIRS & set(p.relative_to(ROOT).parts)
    ]


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading).strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    return {slug(h) for h in HEADING.findall(_prose(page.read_text()))}


def _prose(text: str) -> str:
    """The page without its fenced code blocks (a `# comment` there is no heading)."""
    return re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)


def test_the_docs_folder_has_its_pages():
    names = {p.name for p in PAGES}
    assert "README.md" in names and len(PAGES) >= 8, names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_resolve(page: Path):
    bad = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            bad.append(f"{target}: no file {file}")
        elif anchor and file.suffix == ".md" and anchor not in anchors(file):
            bad.append(f"{target}: no heading #{anchor} in {file.name}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_named_python_files_exist(page: Path):
    files = repo_files()
    missing = sorted(
        {
            name
            for name in PY_PATH.findall(page.read_text())
            if not any(f == name or f.endswith("/" + name) for f in files)
        }
    )
    assert not missing, f"{page.name} names files that do not exist: {missing}"


def readme_commands() -> list[list[str]]:
    commands = []
    for block in CODE_BLOCK.findall((ROOT / "README.md").read_text()):
        for line in block.splitlines():
            words = shlex.split(line, comments=True)
            while words:
                cut = words.index("&&") if "&&" in words else len(words)
                commands.append(words[:cut])
                words = words[cut + 1 :]
    return [c for c in commands if c]


# a command's tool: how many of its first words name it, and how to ask it for --help
TOOLS = {
    ("haptic-guide",): lambda w: [sys.executable, "-m", "app", w[1], "--help"],
    ("pip", "install"): lambda w: [sys.executable, "-m", "pip", "install", "--help"],
    ("python", "-m", "pytest"): lambda w: [sys.executable, "-m", "pytest", "--help"],
    ("mkdir",): lambda w: ["mkdir", "--help"],
}


def tool_of(words: list[str]):
    for prefix, help_argv in TOOLS.items():
        if tuple(words[: len(prefix)]) == prefix:
            return prefix, help_argv
    raise AssertionError(f"a README command with no known tool: {shlex.join(words)}")


@cache
def help_text(argv: tuple[str, ...]) -> str:
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0, f"{shlex.join(argv)} failed: {done.stderr[-500:]}"
    return done.stdout


def test_the_readme_shows_the_quick_start_and_the_four_uses():
    firsts = {tuple(c[:2]) for c in readme_commands()}
    assert ("haptic-guide", "serve") in firsts and ("python", "-m") in firsts
    assert {("haptic-guide", s) for s in ("sweep", "review", "experiment")} <= firsts


@pytest.mark.parametrize("words", readme_commands(), ids=shlex.join)
def test_readme_command_flags_exist(words: list[str]):
    prefix, help_argv = tool_of(words)
    text = help_text(tuple(help_argv(words)))
    flags = [w.split("=", 1)[0] for w in words[len(prefix) :] if w.startswith("-")]
    unknown = [f for f in flags if not re.search(rf"(?<![\w-]){re.escape(f)}(?![\w-])", text)]
    assert not unknown, f"{shlex.join(words)}: not in its --help: {unknown}"
    if prefix == ("haptic-guide",):
        build_parser().parse_args(words[1:])  # values too: a bad choice exits 2 here
