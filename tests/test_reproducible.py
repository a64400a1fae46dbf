"""#44.6: what a rerun reproduces. The same trials in two fresh processes give the same per-step trace, bit
for bit: observation, mask, masked image, the decoder's pick and its base pick, the action. What a long-lived
worker adds (PhysX's persistent contact manifolds carry contact state from one episode into the next) is
measured in BENCHMARKS.md, "Reproducibility", and removed by ``persistent_contacts=False``
(tests/test_bridge.py)."""

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

DRIVER = ROOT / "tests" / "rerun_trace_driver.py"
POLICY = ("diffusion", str(ROOT / "checkpoints" / "diffusion_pick_cube"))


def traces(*runs: tuple[str, ...]) -> list[dict]:
    """Each run (seeds, extra flags...) in a fresh process of its own, two at a time (the machine's cores)."""
    out = []
    for pair in (runs[i:i + 2] for i in range(0, len(runs), 2)):
        procs = [subprocess.Popen([sys.executable, str(DRIVER), "pick_cube", *POLICY, *run], cwd=ROOT, text=True,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE) for run in pair]
        for proc in procs:
            stdout, stderr = proc.communicate(timeout=600)
            assert proc.returncode == 0, stderr[-3000:]
            out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


def first_difference(a: dict, b: dict) -> tuple | None:
    for t, (x, y) in enumerate(zip(a["steps"], b["steps"], strict=False)):
        if x != y:
            return t, x, y
    return None if len(a["steps"]) == len(b["steps"]) else ("length", len(a["steps"]), len(b["steps"]))


@pytest.mark.sim
def test_the_same_trial_in_two_fresh_processes_traces_bit_for_bit():
    """Observation, mask, masked image, the decoder's pick and its base pick, and the action, at every step.
    (What a long-lived worker adds, and persistent_contacts=False removing it: tests/test_bridge.py.)"""
    one, two = traces(("8",), ("8",))
    assert len(one["8"]["steps"]) > 10 and one["8"]["changed_dims"] > 0  # PCD acted: its picks are compared
    assert first_difference(one["8"], two["8"]) is None, first_difference(one["8"], two["8"])
