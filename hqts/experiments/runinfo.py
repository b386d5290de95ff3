"""``run.json``: what ran, where, when, with which versions.

Every experiment command writes one beside its results, so that a table can always be traced
back to the code, the libraries and the machine that produced it.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import shlex
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

from hqts.base.atomic import atomic_write_text

logger = logging.getLogger(__name__)

#: Distributions whose versions are recorded.
PACKAGES = (
    "hqts",
    "dimod",
    "ortools",
    "pyvrp",
    "numpy",
    "dwave-samplers",
    "dwave-optimization",
    "dwave-system",
    "highspy",
    "distributed",
)


@dataclass(frozen=True)
class RunInfo:
    """The provenance of one command.

    Attributes
    ----------
    hqts, python, dimod, ortools, pyvrp
        Versions (``None`` when the package is not installed).
    cpu_model
        The processor's model name.
    cpu_count
        Logical cores of the machine.
    date
        ISO 8601 time (UTC) at which the command started.
    command
        The full command line, shell-quoted.
    platform
        Operating system and architecture.
    packages
        Versions of every distribution in :data:`PACKAGES`.
    extra
        Anything the command adds (its parameters, ...).
    commit
        Git commit of the hqts source that ran, with ``-dirty`` when it had uncommitted
        changes; ``None`` when hqts was not run from a git checkout (an installed wheel).
    """

    hqts: str | None
    python: str
    dimod: str | None
    ortools: str | None
    pyvrp: str | None
    cpu_model: str
    cpu_count: int
    date: str
    command: str
    platform: str
    packages: dict[str, str | None] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)
    commit: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def package_version(name: str) -> str | None:
    """Installed version of a distribution, or ``None``."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def cpu_model() -> str:
    """The CPU model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def source_commit() -> str | None:
    """The git commit of the hqts source tree (``-dirty`` if modified), or ``None``."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return f"{head}-dirty" if dirty else head


def collect_run_info(
    argv: Sequence[str] | None = None, extra: dict[str, Any] | None = None
) -> RunInfo:
    """Gather the provenance of the current process.

    Parameters
    ----------
    argv
        The command line; default ``sys.argv`` (program name included).
    extra
        Parameters of the command, stored under ``extra``.
    """
    args = list(sys.argv if argv is None else argv)
    if args and args[0].endswith(("__main__.py", "/hqts")):
        args[0] = "hqts"
    packages = {name: package_version(name) for name in PACKAGES}
    return RunInfo(
        hqts=packages["hqts"],
        python=platform.python_version(),
        dimod=packages["dimod"],
        ortools=packages["ortools"],
        pyvrp=packages["pyvrp"],
        cpu_model=cpu_model(),
        cpu_count=os.cpu_count() or 1,
        date=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        command=shlex.join(args),
        platform=platform.platform(),
        packages=packages,
        extra=dict(extra or {}),
        commit=source_commit(),
    )


def write_run_info(
    out_dir: str | Path,
    argv: Sequence[str] | None = None,
    extra: dict[str, Any] | None = None,
    name: str = "run.json",
) -> Path:
    """Write ``run.json`` into ``out_dir``.

    An existing file (from an earlier, interrupted invocation that this one resumes) is kept
    under ``"previous"``, so that every invocation that added rows stays on record.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    data = collect_run_info(argv, extra).to_dict()
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            logger.warning("could not read the old %s; overwriting it", path)
        else:
            previous = old.pop("previous", [])
            data["previous"] = [*previous, old]
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")
    return path
