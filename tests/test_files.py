"""Files are written whole or not at all: a failed write leaves the previous file as it was."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from spotgrasp.files import partial_path_for, write_report, write_whole


def test_report_files_hold_what_was_written(tmp_path: Path) -> None:
    files = write_report({"success": 3}, "| a |\n", tmp_path / "results", "demo")
    assert [f.name for f in files] == ["demo.json", "demo.md"]
    assert json.loads(files[0].read_text()) == {"success": 3}
    assert files[1].read_text() == "| a |\n"
    assert sorted(p.name for p in files[0].parent.iterdir()) == ["demo.json", "demo.md"]


def test_an_interrupted_write_leaves_the_previous_file(tmp_path: Path) -> None:
    target = tmp_path / "weights.pt"
    target.write_text("previous")

    def fail_halfway(partial: Path) -> None:
        partial.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_whole(target, fail_halfway)
    assert target.read_text() == "previous"
    assert partial_path_for(target).read_text() == "half"
