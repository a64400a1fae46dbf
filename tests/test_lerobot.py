"""The LeRobot family: lerobot's own classes in the LeRobot venv, served to this venv over the policy-server
protocol, with the observation window's two histories (original and masked) kept apart.

The LeRobot checkpoints here are as good as RANDOM weights: a Diffusion Policy lerobot-train trained for 2 steps on
random demonstrations, and an ACT with random weights (workers/policies/lerobot/scratch.py). They exercise export,
training, loading, sampling, the protocol and the sweep, not task skill.
The tests that need the LeRobot venv skip, saying so, where scripts/setup.sh could not make it."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT
from workers.pcd.config import KDEConfig
from workers.pcd.kde import decide
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
from workers.policies import CheckpointError, check_checkpoint, checkpoint_family, checkpoint_horizon, load_policy
from workers.remote.client import RemotePolicy
from workers.remote.server import PolicyServer, serve_in_thread
from workers.rollout import EpisodeSpec, rollout
from workers.simulators.base import Observation

LEROBOT_PY = ROOT / ".venv-lerobot" / "bin" / "python"
# the LeRobot venv's server is a subprocess that takes ~25 s to load lerobot: not the fast tier
# (marked first: the module's fixture, export + lerobot-train + an ACT build, takes ~2 min; its tests start at once)
needs_lerobot = [pytest.mark.e2e, pytest.mark.first, pytest.mark.skipif(
    not LEROBOT_PY.exists(), reason="scripts/setup.sh creates .venv-lerobot (lerobot 0.4.4 and its torch)")]


def _needs_lerobot(test):
    for mark in needs_lerobot:
        test = mark(test)
    return test
INSTR = "put the spoon on the plate"
# the reproduction's Diffusion Policy (docs/policies.md), less the pretrained ResNet18 (no download here)
TINY_RECIPE = ("--policy.type=diffusion", "--policy.device=cpu", "--policy.push_to_hub=false",
               "--policy.pretrained_backbone_weights=null", "--policy.down_dims=[64,128,256]",
               "--policy.crop_shape=[84,84]", "--policy.n_obs_steps=2", "--policy.horizon=32",
               "--policy.n_action_steps=16", "--policy.noise_scheduler_type=DDIM", "--policy.num_inference_steps=10")


def _obs(step: int, value: int, size: int = 128) -> Observation:
    return Observation(images={"base_camera": np.full((size, size, 3), value, np.uint8)},
                       proprio=np.full(5, value / 255, np.float32), step=step)


def _demos(out: Path, lengths=(40, 36)) -> Path:
    """Demonstrations in `pcd record`'s format (workers/simulators/recorder.py), with random frames and actions:
    the export and training code's input, not skill."""
    out.mkdir(parents=True)
    rng = np.random.default_rng(0)
    for i, steps in enumerate(lengths):
        np.savez_compressed(out / f"episode_{i:06d}.npz",
                            images=rng.integers(0, 255, (steps, 128, 128, 3), dtype=np.uint8),
                            camera=np.str_("base_camera"), masks=np.zeros((steps, 2, 128, 128), bool),
                            mask_names=np.array(["spoon", "plate"]), proprio=rng.random((steps, 5)).astype(np.float32),
                            actions=rng.uniform(-1, 1, (steps, 7)).astype(np.float32), seed=np.int64(100_000 + i),
                            instruction=np.str_(INSTR), task=np.str_("put_on_plate"), shift=np.str_("train"),
                            scene=np.str_("{}"))
    return out


@pytest.fixture(scope="module")
def lerobot_checkpoints(tmp_path_factory):
    """A Diffusion Policy trained for 2 steps by lerobot-train on demonstrations `pcd export-lerobot` wrote (the
    whole data path), and an ACT and a tiny SmolVLA with random weights; made in the LeRobot venv, side by side."""
    if not LEROBOT_PY.exists():
        pytest.skip("scripts/setup.sh creates .venv-lerobot (lerobot 0.4.4 and its torch)")
    out = tmp_path_factory.mktemp("lerobot")
    built = subprocess.Popen([str(LEROBOT_PY), "-m", "workers.policies.lerobot.scratch", str(out), "act", "smolvla"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    demos, dataset = _demos(out / "demos"), out / "dataset"
    export = subprocess.run([sys.executable, "-m", "orchestrator.cli", "export-lerobot", str(demos), str(dataset)],
                            cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert export.returncode == 0, export.stderr[-3000:]
    assert "wrote 2 episodes, 76 frames" in export.stdout
    train = subprocess.run([str(LEROBOT_PY), "-m", "lerobot.scripts.lerobot_train", "--dataset.repo_id=local/dataset",
                            f"--dataset.root={dataset}", *TINY_RECIPE, "--steps=2", "--batch_size=4", "--num_workers=0",
                            "--save_freq=2", "--eval_freq=0", "--wandb.enable=false", f"--output_dir={out / 'train'}"],
                           capture_output=True, text=True, timeout=600, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    assert train.returncode == 0, train.stderr[-3000:]
    assert built.wait(600) == 0, built.stderr.read()[-3000:]
    return {"diffusion": str(out / "train" / "checkpoints" / "000002" / "pretrained_model"), "act": str(out / "act"),
            "smolvla": str(out / "smolvla"), "dataset": str(dataset), "demos": str(demos)}


@pytest.fixture(scope="module")
def served_dp(lerobot_checkpoints):
    policy = load_policy("lerobot", lerobot_checkpoints["diffusion"])
    yield policy
    policy.stop()


# -- without lerobot: the window's histories, on the wire and in the rollout --------------------------------
class _WindowPolicy:
    """Records the windows it is asked about; its actions say which frame it saw last (a fake, for the protocol)."""

    family = "fake"
    observation_window = 3

    class cfg:  # noqa: N801 - what the server reads of a policy
        cameras, image_size, proprio_dim, horizon, action_dim = ("base_camera",), 64, 5, 4, 7

    def __init__(self):
        self.seen: list[list[list[int]]] = []

    def sample_actions(self, obs_batch, instruction, n, seed):
        self.seen.append([[int(v.images["base_camera"][0, 0, 0]) for v in o.window(self.observation_window)]
                          for o in obs_batch])
        return np.zeros((len(obs_batch), n, 4, 7), np.float32)


def test_a_windowed_policy_gets_each_rows_history_over_the_wire_resized():
    policy = _WindowPolicy()
    server = PolicyServer(policy, port=0)
    stop = serve_in_thread(server)
    try:
        client = RemotePolicy(f"ws://127.0.0.1:{server.port}", resize=True)
        assert client.observation_window == 3
        original = _obs(2, 30).with_history((_obs(0, 10), _obs(1, 20)))
        masked = _obs(2, 31).with_history((_obs(1, 21),))  # one earlier view: the oldest repeats
        client.sample_actions([original, masked], INSTR, 2, 0)
        client.sample_actions([_obs(0, 5)], INSTR, 2, 0)  # no history at all: the episode's first step
        client.close()
    finally:
        stop()
    assert policy.seen == [[[10, 20, 30], [21, 21, 31]], [[5, 5, 5]]]


def test_the_server_refuses_a_history_that_does_not_fit_its_rows():
    from workers.contract import HISTORY_KEY, HISTORY_STATE_KEY

    server = PolicyServer(_WindowPolicy(), port=0)
    request = {"observation/image": np.zeros((2, 64, 64, 3), np.uint8), "observation/state": np.zeros((2, 5)),
               "pcd/batch": True, "pcd/num_samples": 2, HISTORY_KEY: np.zeros((1, 2, 64, 64, 3), np.uint8),
               HISTORY_STATE_KEY: np.zeros((1, 2, 5))}
    with pytest.raises(ValueError, match=r"'pcd/history' has shape \[1, 2, 64, 64, 3\]; expected \[2, W-1"):
        server.plan(request)
    request[HISTORY_KEY] = np.zeros((2, 2, 64, 64, 3), np.uint8)
    request[HISTORY_STATE_KEY] = np.full((2, 2, 5), np.nan)
    with pytest.raises(ValueError, match="'pcd/history_state' must be finite numbers"):
        server.plan(request)


class _Sim:
    instruction, task_objects, max_steps = INSTR, ("spoon",), 6

    def reset(self, seed):
        self.t = 0
        return _obs(0, 0, 16)

    def step(self, action):
        self.t += 1
        return _obs(self.t, 10 * self.t, 16), False, False


class _Masker:
    """Masked frames are the original + 1; the mask fails on step 3."""

    def reset(self, obs, instruction, objects):
        pass

    def mask(self, obs):
        class Result:
            ok = obs.step != 3
            masks = {}
            timings = {}
            masked = obs.with_images({c: im + 1 for c, im in obs.images.items()})
        return Result()


class _ChunkAgent:
    """Decides a chunk of 2 every other step and records the windows it saw."""

    observation_window = 2

    def __init__(self):
        self.windows = []

    def act(self, obs, masked, instruction, decoder):
        first = lambda o: None if o is None else [int(v.images["base_camera"][0, 0, 0]) for v in o.window(2)]  # noqa: E731
        self.windows.append((first(obs), first(masked)))
        info = {"planned": [(np.zeros(7, np.float32), {})]}
        return np.zeros(7, np.float32), info


def test_the_rollout_keeps_the_original_and_masked_histories_apart_through_open_loop_steps():
    agent = _ChunkAgent()
    rollout(_Sim(), agent, _Masker(), EpisodeSpec(seed=0, decoder=None))
    # decisions at steps 0, 2, 4; each sees the step before it (run open loop) and itself. Step 3's mask
    # failed: its frame enters the masked history as the original (30, not 31)
    assert agent.windows == [([0, 0], [1, 1]), ([10, 20], [11, 21]), ([30, 40], [30, 41])]


def test_kde_pm_picks_the_same_sample_under_a_per_dimension_affine_map():
    """Why contrasting unnormalised LeRobot actions decodes as the authors' port does on normalised ones."""
    rng = np.random.default_rng(3)
    x, xm = rng.normal(size=(24, 16, 7)), rng.normal(size=(24, 16, 7)) + 0.3
    scale, shift = rng.uniform(0.2, 5.0, size=7), rng.normal(size=7)
    cfg = KDEConfig(alpha=1.0, bandwidth_factor=1.0, keep_threshold=0.5, std_ddof=1, safe=False)  # the torch path
    a, b = decide(x, xm, cfg).action, decide(x * scale + shift, xm * scale + shift, cfg).action
    np.testing.assert_allclose(a * scale + shift, b, rtol=1e-9, atol=1e-9)


def test_one_sample_is_the_base_policys_own_decision_and_pcd_is_refused_one(tmp_path):
    """num_samples 1: the policy as LeRobot runs it (one sampled chunk), for a base arm; PCD needs a spread."""
    from orchestrator.config import ConfigError, load_config
    from orchestrator.grid import expand
    from workers.pcd.kde import base_action

    x = np.random.default_rng(0).normal(size=(1, 16, 7))
    for cfg in (KDEConfig(alpha=0.0), KDEConfig(alpha=0.0, safe=False)):
        np.testing.assert_array_equal(base_action(x, cfg), x[0])
    path = tmp_path / "one.yaml"
    path.write_text(f"name: one\nstore: {tmp_path / 'one.sqlite'}\ntasks: [pick_cube]\n"
                    f"policies: {{d: {ROOT / 'checkpoints' / 'diffusion_pick_cube'}}}\n"
                    "subgrids:\n- {method: [base], num_samples: [1]}\n- {method: [base, pcd], alpha: [1.0]}\n"
                    "episodes: 2\n")
    assert {t.num_samples for t in expand(load_config(path))} == {1, 24}
    path.write_text(path.read_text().replace("- {method: [base], num_samples: [1]}\n", "")
                    .replace("alpha: [1.0]}", "alpha: [1.0], num_samples: [1]}"))
    with pytest.raises(ConfigError, match="1 sample with method 'pcd', which needs >= 2"):
        load_config(path)


class _Deterministic(_WindowPolicy):
    """A served policy that says it samples nothing (a LeRobot ACT behind `pcd serve`)."""

    observation_window = 1
    served_metadata = {"lerobot_type": "act", "sampled": False}


def test_a_served_policy_that_samples_nothing_is_refused_pcd_and_runs_as_base(tmp_path):
    from orchestrator.config import ConfigError, load_config

    server = PolicyServer(_Deterministic(), port=0)
    stop = serve_in_thread(server)
    try:
        path = tmp_path / "served.yaml"
        path.write_text(f"name: served\nstore: {tmp_path / 's.sqlite'}\ntasks: [pick_cube]\n"
                        f"policies: {{p: ws://127.0.0.1:{server.port}}}\ngrid: {{method: [base, pcd], alpha: [1.0]}}\n"
                        "episodes: 1\n")
        with pytest.raises(ConfigError, match="'pcd' on policy 'p': the server .* samples no actions"):
            load_config(path)
        path.write_text(path.read_text().replace("[base, pcd]", "[base]"))
        assert load_config(path).name == "served"
    finally:
        stop()


def test_a_server_started_for_a_replica_ends_when_the_replica_dies():
    """The LeRobot server's --exit-with watchdog (workers.policies.lerobot.exit_with), on a stand-in child: its
    parent dies without cleaning up (os._exit, as a killed replica does), and the child ends on its own."""
    import time

    child = ("import os, time\nfrom workers.policies.lerobot import exit_with\nexit_with(os.getppid())\n"
             "print('up', flush=True)\ntime.sleep(60)\n")
    parent = ("import os, subprocess, sys\n"
              f"c = subprocess.Popen([sys.executable, '-c', {child!r}], stdout=subprocess.PIPE, "
              "stderr=subprocess.DEVNULL, text=True)\nc.stdout.readline()\nprint(c.pid, flush=True)\nos._exit(0)\n")
    done = subprocess.run([sys.executable, "-c", parent], cwd=ROOT, capture_output=True, text=True, timeout=60)
    status = Path(f"/proc/{int(done.stdout.split()[-1])}/status")

    def alive() -> bool:
        try:
            return "zombie" not in status.read_text().lower()
        except FileNotFoundError:
            return False

    deadline = time.monotonic() + 15
    while alive() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not alive()


# -- with lerobot -------------------------------------------------------------------------------------------
@_needs_lerobot
def test_a_lerobot_checkpoint_is_recognised_checked_and_refused_when_damaged(lerobot_checkpoints, tmp_path):
    dp = lerobot_checkpoints["diffusion"]
    assert checkpoint_family(dp) == "lerobot" and check_checkpoint(dp) == "lerobot"
    assert checkpoint_horizon(dp) == 16  # the executed chunk (n_action_steps), not the 32-step prediction
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "config.json").write_text(Path(dp, "config.json").read_text())
    (broken / "model.safetensors").write_bytes(Path(dp, "model.safetensors").read_bytes()[:1000])  # truncated
    with pytest.raises(CheckpointError, match="model.safetensors is damaged"):
        check_checkpoint(str(broken))


@_needs_lerobot
def test_a_lerobot_diffusion_policy_samples_paired_chunks_from_its_window(served_dp):
    assert served_dp.metadata["lerobot_type"] == "diffusion" and served_dp.observation_window == 2
    now = _obs(1, 120).with_history((_obs(0, 60),))
    twin = _obs(1, 120).with_history((_obs(0, 60),))
    other_past = _obs(1, 120).with_history((_obs(0, 200),))
    x = served_dp.sample_actions([now, twin, other_past], INSTR, 24, 7)
    assert x.shape == (3, 24, 16, 7) and np.isfinite(x).all()
    np.testing.assert_allclose(x[0], x[1], atol=1e-5)  # same window, same noises: paired
    assert np.abs(x[0] - x[2]).max() > 1e-3  # the earlier view is read
    np.testing.assert_allclose(served_dp.sample_actions([now], INSTR, 24, 7)[0], x[0], atol=1e-4)  # seeded
    assert np.abs(served_dp.sample_actions([now], INSTR, 24, 8)[0] - x[0]).max() > 1e-3

    agent = PCDSampleAgent(served_dp)
    assert agent.observation_window == 2
    masked = _obs(1, 30).with_history((_obs(0, 30),))
    action, info = agent.act(now, masked, INSTR, SampleDecoding(kde=KDEConfig(alpha=1.0), chunk_execution=16))
    assert action.shape == (7,) and len(info["planned"]) == 15
    assert info["changed_dims"] > 0  # random weights: the masked window moves some picks


@pytest.mark.sim
@pytest.mark.ray
@_needs_lerobot
def test_pcd_sweep_runs_a_lerobot_checkpoint_base_and_pcd_and_refuses_pcd_on_act(lerobot_checkpoints, tmp_path):
    from workers.policies.lerobot.half import half_copy

    half = str(half_copy(lerobot_checkpoints["diffusion"], tmp_path / "dp16"))  # as checkpoints/ holds them
    store = tmp_path / "lr.sqlite"
    cfg = tmp_path / "lr.yaml"
    cfg.write_text(textwrap.dedent(f"""
        name: lerobot_tiny
        store: {store}
        tasks: [put_on_plate]
        policies: {{dp: {half}}}
        grid: {{method: [base, pcd], alpha: [1.0], chunk_execution: [16], annotator: [gt], tracker: [gt],
                inpainter: [telea]}}
        episodes: 1
        max_steps: 18
    """))
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(cfg), "--no-wandb"], cwd=ROOT,
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    import sqlite3

    rows = sqlite3.connect(store).execute("SELECT status, spec, result FROM trials").fetchall()
    assert sorted(json.loads(s)["method"] for _, s, _ in rows) == ["base", "pcd"]
    assert all(status == "ok" for status, _, _ in rows), rows
    results = [json.loads(r) for _, _, r in rows]
    assert all(r["steps"] == 18 for r in results)

    act = tmp_path / "act.yaml"
    act.write_text(cfg.read_text().replace(half, lerobot_checkpoints["act"]))
    refused = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(act), "--dry-run"], cwd=ROOT,
                             capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2
    assert "'pcd' on policy 'dp': a LeRobot 'act' policy acts deterministically" in refused.stderr
    act.write_text(act.read_text().replace("method: [base, pcd]", "method: [base]")  # as base it runs
                   .replace("chunk_execution: [16]", "chunk_execution: [8]"))  # (its whole chunk: 8 actions)
    accepted = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(act), "--dry-run"], cwd=ROOT,
                              capture_output=True, text=True, timeout=300)
    assert accepted.returncode == 0, accepted.stderr[-2000:]


@_needs_lerobot
def test_exported_demonstrations_read_back_through_lerobots_own_dataset_class(lerobot_checkpoints):
    code = textwrap.dedent(f"""
        import json
        from lerobot.datasets.lerobot_dataset import LeRobotDataset
        d = LeRobotDataset("local/dataset", root={lerobot_checkpoints['dataset']!r})
        last = d[d.meta.total_frames - 1]
        print(json.dumps({{"episodes": d.meta.total_episodes, "frames": d.meta.total_frames, "fps": d.fps,
                          "image": list(d[0]["observation.images.base_camera"].shape),
                          "action0": d[0]["action"].tolist(), "state_last": last["observation.state"].tolist(),
                          "episode_last": int(last["episode_index"]), "task": d[0]["task"]}}))
    """)
    read = subprocess.run([str(LEROBOT_PY), "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "HF_HUB_OFFLINE": "1"})
    assert read.returncode == 0, read.stderr[-3000:]
    got = json.loads(read.stdout.strip().splitlines()[-1])
    with np.load(Path(lerobot_checkpoints["demos"]) / "episode_000000.npz") as first, \
            np.load(Path(lerobot_checkpoints["demos"]) / "episode_000001.npz") as second:
        np.testing.assert_array_equal(np.float32(got["action0"]), first["actions"][0])
        np.testing.assert_array_equal(np.float32(got["state_last"]), second["proprio"][-1])
    assert (got["episodes"], got["frames"], got["fps"], got["image"]) == (2, 76, 10, [3, 96, 96])
    assert got["episode_last"] == 1 and got["task"] == INSTR


@_needs_lerobot
def test_a_flow_matching_lerobot_policy_samples_through_the_same_path(lerobot_checkpoints):
    """SmolVLA with RANDOM weights on a tiny local SmolVLM (workers/policies/lerobot/scratch.py): lerobot's classes,
    its saved tokenizer and processors, served like the Diffusion Policy; the noises are ours, paired and seeded."""
    policy = load_policy("lerobot", lerobot_checkpoints["smolvla"])
    try:
        assert policy.metadata["lerobot_type"] == "smolvla" and policy.observation_window == 1
        obs, masked = _obs(0, 120), _obs(0, 30)
        x = policy.sample_actions([obs, masked], INSTR, 6, 3)
        assert x.shape == (2, 6, 8, 7) and np.isfinite(x).all()
        np.testing.assert_allclose(policy.sample_actions([obs], INSTR, 6, 3)[0], x[0], atol=1e-5)  # paired, seeded
        assert np.abs(x[0] - x[1]).max() > 1e-4  # the image is read
        assert np.abs(policy.sample_actions([obs], INSTR, 6, 4)[0] - x[0]).max() > 1e-3
        action, info = PCDSampleAgent(policy).act(obs, masked, INSTR, SampleDecoding(kde=KDEConfig(alpha=1.0),
                                                                                   num_samples=6, chunk_execution=8))
        assert action.shape == (7,) and len(info["planned"]) == 7
    finally:
        policy.stop()


def test_the_studys_table_script_pairs_each_arm_with_each_base_by_cell_and_seed():
    """scripts/lerobot_authors_table.py on made-up outcomes: what the pre-registration's tests compute."""
    from types import SimpleNamespace

    sys.path.insert(0, str(ROOT / "scripts"))
    import lerobot_authors_table as table

    def spec(method, annotator, num_samples, policy, seed):
        return SimpleNamespace(method=method, annotator=annotator, num_samples=num_samples, task="bridge_carrot_plate",
                               policy=policy, shift="train", chunk_execution=16, seed=seed)

    results = []
    for policy, pcd_wins in (("dp_bcp_50", lambda s: s % 2 == 0), ("dp_bcp_300", lambda s: False)):
        for s in range(48):
            results += [(spec("base", None, 1, policy, s), {"success_any": False}),
                        (spec("base", None, 24, policy, s), {"success_any": s < 12}),
                        (spec("pcd", "gt", 24, policy, s), {"success_any": pcd_wins(s)}),
                        (spec("pcd", "placebo", 24, policy, s), {"success_any": False})]
    arms = table.by_arm(results)
    pooled = "\n".join(table.pooled_rows(arms))
    assert "| PCD | base1 | 1 | 48 | +50.0 [" in pooled and "PCD helps in the authors' setting" in pooled
    assert "| placebo | base1 | 1 | 48 | +0.0 [" in pooled and "no detectable effect" in pooled
    cells = "\n".join(table.cell_rows(arms))
    assert "| dp_bcp_50 | train | 16 | PCD | base1 | 48 | +50.0" in cells
    assert "12 / 0, 0.000488 |" in cells  # the 12 even placements won twice each; odd ones tie
    assert "| bridge_carrot_plate | +50.0 | +0.0 | +50.0 [" in "\n".join(table.data_rows(arms))
