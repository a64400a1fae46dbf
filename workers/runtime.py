"""Process-level settings every worker needs: cache folders, rendering, thread counts.

Rendering on a CPU-only machine needs the software Vulkan that scripts/setup_vulkan.sh unpacks;
LD_LIBRARY_PATH is read only at process start, so entry points call ``ensure_render_env`` before
anything imports SAPIEN, and re-exec themselves once if the variables were missing.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent


def cache_dir() -> Path:
    return Path(os.environ.get("PCD_CACHE", PROJECT_ROOT / ".cache"))


def render_env() -> dict[str, str]:
    """Environment variables for headless ManiSkill/SAPIEN rendering and quiet, prompt-free runs."""
    cache = cache_dir()
    env = {
        "MS_ASSET_DIR": os.environ.get("MS_ASSET_DIR", str(cache / "ms_assets")),
        "MESA_SHADER_CACHE_DIR": os.environ.get("MESA_SHADER_CACHE_DIR", str(cache / "mesa_shader")),
        "MS_SKIP_ASSET_DOWNLOAD_PROMPT": "1",
        "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
        # lavapipe's rasteriser threads: one per simulator process, so that two workers on two cores do not
        # fight (measured 2-10% faster per step than the default, BENCHMARKS.md "Throughput")
        "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS", "1"),
    }
    root = cache / "vulkan" / "root"
    icds = sorted((root / "usr/share/vulkan/icd.d").glob("lvp_icd*.json"))
    if icds and "VK_ICD_FILENAMES" not in os.environ:
        env["VK_ICD_FILENAMES"] = str(icds[0])
        lib = str(root / "usr/lib/x86_64-linux-gnu")
        old = os.environ.get("LD_LIBRARY_PATH", "")
        if lib not in old.split(":"):
            env["LD_LIBRARY_PATH"] = f"{lib}:{old}" if old else lib
    return env


def ensure_render_env(reexec: bool = True) -> None:
    """Apply ``render_env``; re-exec the process once if LD_LIBRARY_PATH had to change."""
    env = render_env()
    needs_reexec = "LD_LIBRARY_PATH" in env and env["LD_LIBRARY_PATH"] != os.environ.get("LD_LIBRARY_PATH")
    os.environ.update(env)
    if needs_reexec and reexec and not os.environ.get("PCD_REEXECED"):
        os.environ["PCD_REEXECED"] = "1"
        os.execv(sys.executable, [sys.executable, *sys.orig_argv[1:]])


class StepWatchdog:
    """Calls ``on_expire`` (default: ``os._exit(3)``) if no ``beat()`` arrives for ``timeout_s``
    while armed. A hung simulator step (a Vulkan stall inside C++) never returns to Python, so only
    a second thread can notice; killing the process lets the scheduler retry the trial elsewhere."""

    def __init__(self, timeout_s: float, on_expire=None):

        self.timeout_s, self.on_expire = timeout_s, on_expire or (lambda: os._exit(3))
        self._last, self._armed = 0.0, False
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def beat(self) -> None:

        self._last, self._armed = time.monotonic(), True

    def disarm(self) -> None:
        self._armed = False

    def _watch(self) -> None:

        while True:
            time.sleep(min(1.0, self.timeout_s / 4))
            if self._armed and time.monotonic() - self._last > self.timeout_s:
                self._armed = False
                self.on_expire()


def set_threads(n: int = 1) -> None:
    """One torch thread per Ray CPU: measured faster than 2 under load on these machines."""
    import torch  # lazy: torch (seconds to import) only where tensors are made

    torch.set_num_threads(max(1, n))
    os.environ.setdefault("OMP_NUM_THREADS", str(max(1, n)))
