"""Content keys of report runs: a run is redone only when something it reads changed.

key = sha256 of the script's bytes, the scenario file's bytes, the scenario name, the
override text, the further arguments, the bytes of every source file of the package and
of the robot models (this `report` folder excepted: it reads runs, it does not make
them), the extra inputs a job names, and the Drake version.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
from pathlib import Path

from drake_locomotion.report.figures import Job

# Folders (relative to the repository root) whose files every run depends on.
SOURCE_FOLDERS = ("drake_locomotion", "models")
# ... except these, which only read the runs' results.
EXCLUDED_FOLDERS = ("drake_locomotion/report",)
# File endings that are sources (bytecode and editor files are not).
SOURCE_SUFFIXES = (".py", ".urdf", ".sdf", ".xml", ".obj", ".yaml", ".json")


def _files_under(root: Path, folder: str, suffixes=None) -> list[Path]:
    base = root / folder
    if base.is_file():
        return [base]
    files = []
    for path in sorted(base.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if not path.is_file() or "__pycache__" in path.parts:
            continue
        if any(rel == ex or rel.startswith(ex + "/") for ex in EXCLUDED_FOLDERS):
            continue
        if suffixes is not None and path.suffix not in suffixes:
            continue
        files.append(path)
    return files


def _hash_files(h, root: Path, files: list[Path]) -> None:
    for path in files:
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(path.read_bytes()).digest())


def source_digest(root: str | Path) -> str:
    """sha256 over the package's and the models' source files (names and bytes)."""
    root = Path(root)
    h = hashlib.sha256()
    for folder in SOURCE_FOLDERS:
        _hash_files(h, root, _files_under(root, folder, SOURCE_SUFFIXES))
    return h.hexdigest()


def drake_version() -> str | None:
    try:
        return importlib.metadata.version("drake")
    except importlib.metadata.PackageNotFoundError:
        return None


def job_key(job: Job, root: str | Path, sources: str | None = None) -> str:
    """The content key of one job (see the module docstring); `sources` is
    `source_digest(root)`, computed once for many jobs."""
    root = Path(root)
    h = hashlib.sha256()

    def part(label: str, data: bytes) -> None:
        h.update(label.encode() + b"\0" + hashlib.sha256(data).digest())

    part("script", (root / job.script).read_bytes())
    part("argv", "\0".join([job.script, *job.args]).encode())
    if job.scenario_file is not None:
        scenario = root / job.scenario_file
        part("scenario_file", scenario.read_bytes() if scenario.is_file() else b"<missing>")
        part("scenario_name", (job.scenario_name or "").encode())
        part("scenario_text", job.scenario_text.encode())
    for item in job.inputs:
        sub = hashlib.sha256()
        _hash_files(sub, root, _files_under(root, item))
        part(f"input {item}", sub.digest())
    part("sources", (sources or source_digest(root)).encode())
    part("drake", str(drake_version()).encode())
    return h.hexdigest()
