"""What produced a trial: the code version, the installed package set, the assets read. Stored beside each
trial's result (``trials.provenance``), never in its id, so a sweep resumes across commits and a report
can say where one cell's trials ran on different code.

    {"code": {"commit": "3f2c...", "dirty": false},   # the driver's checkout (code_version)
     "packages": "sha256:...",                          # the worker's installed distributions (packages_hash)
     "assets": "sha256:..." | null}                     # the files the task reads, where it reads any (assets_hash)

Outside a git checkout (a wheel install, a Ray job's uploaded working dir without ``.git``) the code version
is ``PCD_CODE_VERSION`` where the submitter sets it (``ray job submit --runtime-env-json
'{"env_vars": {"PCD_CODE_VERSION": "<commit>"}}'``), else ``{"commit": null, "dirty": null}``.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import os
import site
import subprocess
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
# Results stores live in the tree and change while a sweep writes them: they do not make the code dirty.
NOT_CODE = (":(exclude)*.sqlite", ":(exclude)*.sqlite-*", ":(exclude)*.lock")


def code_version(root: Path = PROJECT_ROOT) -> dict:
    """``{"commit", "dirty"}`` of the checkout at ``root``: dirty where a tracked file differs from the
    commit or an untracked, unignored file exists, results stores aside."""
    if os.environ.get("PCD_CODE_VERSION"):
        return {"commit": os.environ["PCD_CODE_VERSION"], "dirty": None}

    def git(*args: str) -> str | None:
        try:
            proc = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            return None
        return proc.stdout if proc.returncode == 0 else None

    commit = git("rev-parse", "HEAD")
    if commit is None:
        return {"commit": None, "dirty": None}
    status = git("status", "--porcelain", "--", ".", *NOT_CODE)
    return {"commit": commit.strip(), "dirty": None if status is None else bool(status.strip())}


@functools.cache
def packages_hash() -> str:
    """sha256 over the sorted ``name==version`` of every distribution installed in this interpreter's
    site-packages. Not whatever sys.path holds: a Ray worker adds Ray's vendored ``thirdparty_files`` (and
    ``import ray`` does too), so the driver and its workers would otherwise disagree on one install."""
    found = importlib.metadata.distributions(path=[*site.getsitepackages(), site.getusersitepackages()])
    pins = sorted({f"{(d.metadata['Name'] or '').lower()}=={d.version}" for d in found})
    return "sha256:" + hashlib.sha256("\n".join(pins).encode()).hexdigest()


@functools.cache
def _file_hash(path: str, size: int, mtime_ns: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def assets_hash(files: list[Path], root: Path) -> str | None:
    """sha256 over the relative path and content of each of ``files`` (a folder: every file under it) that
    exists, with the missing ones named as missing; None for a task that reads no downloaded assets."""
    if not files:
        return None
    digest = hashlib.sha256()
    for path in sorted({Path(p) for p in files}):
        found = sorted(q for q in path.rglob("*") if q.is_file()) if path.is_dir() else [path]
        for q in found:
            rel = os.path.relpath(q, root)
            if q.is_file():
                st = q.stat()
                digest.update(f"{rel}\0{_file_hash(str(q), st.st_size, st.st_mtime_ns)}\n".encode())
            else:
                digest.update(f"{rel}\0missing\n".encode())
    return "sha256:" + digest.hexdigest()
