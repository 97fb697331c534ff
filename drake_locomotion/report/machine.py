"""The machine a run was measured on: CPU model, cores, Drake, Python, git commit."""

from __future__ import annotations

import os
import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path

from drake_locomotion.report.cache import drake_version


def cpu_model(cpuinfo: str | Path = "/proc/cpuinfo") -> str:
    """The first "model name" of /proc/cpuinfo (platform.processor() elsewhere)."""
    try:
        for line in Path(cpuinfo).read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def simd_kernels() -> str:
    """Which vector instructions the floating-point kernels run on: "avx512", "avx2" or
    "baseline". PIQP loads its AVX-512 or AVX2 build by the CPU, and numpy and
    OpenBLAS dispatch the same way, so two CPUs of different kinds solve the same
    programs to different last bits; closed loops at the edge of their margins can
    then end differently (docs/notes/full_physics.md, round 11)."""
    try:
        from piqp import instruction_set
    except ImportError:
        return "baseline"
    if instruction_set.avx512f:
        return "avx512"
    return "avx2" if instruction_set.avx2 else "baseline"


def git_commit(root: str | Path) -> str | None:
    """HEAD's hash, with "+dirty" when tracked files differ from it; None outside git."""

    def git(*args):
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=30)

    try:
        head = git("rev-parse", "HEAD")
        if head.returncode != 0:
            return None
        dirty = git("status", "--porcelain", "--untracked-files=no").stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty else "")


def machine_info(root: str | Path) -> dict:
    """Where and with what the runs of this invocation are measured."""
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "simd": simd_kernels(),
        "drake": drake_version(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "git_commit": git_commit(root),
    }


def utc_now() -> str:
    """The time now, "YYYY-MM-DD HH:MM UTC"."""
    return datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
