"""Files written whole or not at all: each is written to `<stem>.partial<suffix>` beside its target
and renamed onto it, so an interrupted run leaves the file that was there before as it was."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any


def partial_path_for(path: str | os.PathLike[str]) -> Path:
    """Where a file for `path` is written until it is complete."""
    target = Path(path)
    return target.with_name(f"{target.stem}.partial{target.suffix}")


def write_whole(target: Path, write: Callable[[Path], Any]) -> Path:
    """Let `write` fill the partial file, then rename it onto `target`."""
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = partial_path_for(target)
    write(partial)
    partial.replace(target)
    return target


def write_text(target: Path, text: str) -> Path:
    return write_whole(target, lambda partial: partial.write_text(text, encoding="utf-8"))


def save_figure(figure: Any, target: Path, **savefig: Any) -> Path:
    """A matplotlib figure, in the format its target's suffix names."""
    return write_whole(
        target, lambda partial: figure.savefig(partial, format=target.suffix[1:], **savefig)
    )


def write_report(report: dict, table: str, out_dir: Path, name: str) -> list[Path]:
    """A benchmark's `<name>.json` (every number) and `<name>.md` (its table)."""
    return [
        write_text(out_dir / f"{name}.json", json.dumps(report, indent=2) + "\n"),
        write_text(out_dir / f"{name}.md", table),
    ]
