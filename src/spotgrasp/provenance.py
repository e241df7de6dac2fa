"""What a number was measured on and with: the machine and the commit, for every benchmark and
every trained model."""

from __future__ import annotations

import os
import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def git_commit() -> str | None:
    """The checked-out commit of this repository, or None outside a git checkout."""
    try:
        result = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=False, cwd=REPO
        )
    except OSError:
        return None
    return result.stdout.strip() or None


def machine_info() -> dict:
    """The machine, its load (other work sharing it), Python, the commit and the date."""
    return {
        "machine": platform.machine(),
        "processor": _cpu_model(),
        "cpus": os.cpu_count(),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "python": platform.python_version(),
        "commit": git_commit(),
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }


def machine_line(report: dict) -> str:
    """Where and when a report ran (its `machine_info`), as its table's first line."""
    return (
        f"{report['processor']}, {report['cpus']} CPUs (load {report['load_average_1min']}), "
        f"commit {report['commit']}, {report['date']}."
    )


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"
