"""The repository stands alone: no tracked file names a path outside it or a machine's own path."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# A sibling folder of the checkout, a machine's home or work folders, a work brief. The
# fragments are joined here so this file does not spell out what it looks for.
_SIBLING = r"\.\./" + "shared"
_FORBIDDEN_PARTS = (
    _SIBLING + r"\b",
    r"(?<![\w.])" + "shared" + r"/data\b",
    "/" + "work/",
    "/" + "root/",
    "/" + r"home/[a-z_]",
    "/" + "Users/",
    "hel" + "per_brief",
)
FORBIDDEN = re.compile("|".join(_FORBIDDEN_PARTS))
# Real captures are byte-identical copies of other projects' files: their text is theirs.
EXEMPT_PREFIXES = ("tests/data/",)


def tracked_text_files() -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout
    files = []
    for name in out.split("\0"):
        if not name or name.startswith(EXEMPT_PREFIXES):
            continue
        path = ROOT / name
        if path.is_file():
            files.append(path)
    return files


def offending_lines(path: Path) -> list[str]:
    """``file:line: text`` for every line of ``path`` that names a forbidden path (binary files skipped)."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return []
    rel = path.relative_to(ROOT)
    return [
        f"{rel}:{n}: {line.strip()[:120]}"
        for n, line in enumerate(text.splitlines(), start=1)
        if FORBIDDEN.search(line)
    ]


def test_pattern_catches_what_it_must() -> None:
    bad_paths = (
        "see .." + "/sha" + "red/data/ais",
        "/wo" + "rk/main/.venv",
        "/ro" + "ot/.cache",
        "docs/hel" + "per_brief.md",
    )
    for bad in bad_paths:
        assert FORBIDDEN.search(bad), bad
    for fine in ("/opt/ros/jazzy/setup.bash", "/dev/ttyUSB0", "tests/data/nmea", "socket://host:10110"):
        assert not FORBIDDEN.search(fine), fine


def test_no_tracked_file_names_a_path_outside_the_repository() -> None:
    files = tracked_text_files()
    assert len(files) > 100, "git ls-files found too few files: is this a git checkout?"
    hits = [hit for path in files for hit in offending_lines(path)]
    assert not hits, "tracked files name paths outside the repository:\n" + "\n".join(hits)
