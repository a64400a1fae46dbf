"""SIMPLER Bridge scenes (#29). The asset checks run everywhere; the scenes themselves need the Bridge assets,
which the lab keeps beside the checkout (never copied into it): tests point MS_ASSET_DIR at that folder in a
child process (ManiSkill fixes its asset folder when first imported) and skip, naming the download command,
where it is absent."""

import json
import os
import runpy
import subprocess
import sys

import pytest

from tests.conftest import ROOT
from workers.simulators.bridge_assets import DOWNLOAD

SHARED = ROOT.parent / "shared" / "simpler_bridge"
needs_assets = pytest.mark.skipif(not (SHARED / "data").is_dir(),
                                  reason=f"no Bridge assets at {SHARED}; on a machine with network: {DOWNLOAD}")
RUNNABLE = ("bridge_carrot_plate", "bridge_spoon_towel", "bridge_stack_cube")


def test_assets_check_without_assets_names_every_file_and_the_download(tmp_path):
    from workers.simulators.tasks.simpler import check_lines

    lines, runnable = check_lines(root=tmp_path)
    text = "\n".join(lines)
    assert not runnable and DOWNLOAD in text
    for task in (*RUNNABLE, "bridge_eggplant_basket"):
        assert f"{task} (" in text and "cannot run" in next(line for line in lines if line.startswith(task))
    assert "wx250s.urdf" in text and "bridge_real_eval_1.png" in text


@needs_assets
def test_assets_check_with_the_shared_assets_is_truthful(capsys):
    """Three tasks run on the flat stand-in for the missing scanned stage; the eggplant task cannot (its visual
    mesh and its sink stage are absent), so the command exits 1."""
    from orchestrator.cli import main

    assert main(["assets", "check", "--asset-dir", str(SHARED)]) == 1
    out = capsys.readouterr().out
    verdicts = {line.split(" (")[0]: line for line in out.splitlines() if line.startswith("bridge_")}
    for task in RUNNABLE:
        assert "runs on the flat stand-in" in verdicts[task]
    assert "cannot run: 2 file(s) missing" in verdicts["bridge_eggplant_basket"]
    assert "eggplant/textured.glb" in out and "bridge_table_1_v2.glb" in out
    assert main(["assets", "check", "--asset-dir", str(SHARED), "--task", "bridge_carrot_plate"]) == 0


SCENE_CHECK = """
import json, sys
import numpy as np
from workers.runtime import ensure_render_env
ensure_render_env()
from workers.simulators.base import policy_view
from workers.simulators.maniskill import ManiSkillSimulator
from workers.simulators.tasks.simpler import AssetsMissingError
out = {}
for task in sys.argv[1:]:
    sim = ManiSkillSimulator(task, image_size=128)
    obs = sim.reset(seed=0)
    for _ in range(2):
        obs, success, done = sim.step(np.zeros(7, dtype=np.float32))
    closing = [0, 0, 0, 0, 0, 0, -1]  # the gripper closes on nothing: the fingers must reach their stop
    for _ in range(5):
        sim.step(np.asarray(closing, dtype=np.float32))
    fingers = sim.unwrapped.agent.robot.get_qpos()[0, -2:].numpy().tolist()
    cam = sim.task.camera
    seg = obs.segmentation[cam]
    out[task] = {"shape": list(obs.images[cam].shape), "stage": sim.stage, "policy_size": sim.policy_size,
                 "policy_shape": list(policy_view(obs, sim.policy_size).images[cam].shape),
                 "object_pixels": {n: int(np.isin(seg, ids).sum()) for n, ids in obs.object_ids.items()},
                 "instruction": sim.instruction, "mean": float(obs.images[cam].mean()),
                 "gripper": sim.gripper, "fingers": fingers}
    sim.close()
try:
    ManiSkillSimulator("bridge_eggplant_basket")
    out["eggplant"] = "built"
except AssetsMissingError as err:
    out["eggplant"] = str(err)
print(json.dumps(out))
"""


@needs_assets
@pytest.mark.sim
def test_the_bridge_scenes_build_step_and_render_at_simplers_camera():
    """SIMPLER's 3rd-view camera at 640x480 with the real photo overlaid; the policy's view is the frame
    resized to its input; GT masks see both task objects; the stage is recorded as the stand-in."""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", SCENE_CHECK, *RUNNABLE], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    for task in RUNNABLE:
        got = out[task]
        assert got["shape"] == [480, 640, 3] and got["policy_shape"] == [128, 128, 3] and got["policy_size"] == 128
        assert got["stage"] == "substitute" and got["gripper"] == "exclusions"
        assert max(got["fingers"]) < 0.02, got["fingers"]  # open is 0.037; jammed fingers stay there
        assert len(got["object_pixels"]) == 2 and all(n > 200 for n in got["object_pixels"].values()), got
        assert 20 < got["mean"] < 235  # the photo, not a blank frame
    assert out["bridge_carrot_plate"]["instruction"] == "put carrot on plate"
    assert "eggplant/textured.glb" in out["eggplant"] and DOWNLOAD in out["eggplant"]


@needs_assets
@pytest.mark.sim
@pytest.mark.ray
@pytest.mark.e2e
def test_a_bridge_smoke_sweep_through_a_policy_served_over_openpi(tmp_path):
    """The path a lab takes with its own Octo or π0 server: `pcd sweep` on bridge_carrot_plate, the policy behind
    `pcd serve` (openpi's protocol), base and PCD with GT masks at SIMPLER's camera. The policy is a random-weight
    diffusion checkpoint the test builds (it reads 3rd_view_camera at 128 px): this checks the path, not skill."""
    import sqlite3
    import textwrap
    import time
    from dataclasses import replace

    import torch

    from tests.test_job_submit import free_port
    from tests.test_policy import SMALL_DIFF
    from workers.policies.base import write_checkpoint
    from workers.policies.diffusion.modeling import DiffusionPolicyNet

    cfg = replace(SMALL_DIFF, image_size=128, cameras=("3rd_view_camera",))
    torch.manual_seed(0)
    write_checkpoint(tmp_path / "ckpt", "diffusion", cfg.to_dict(), DiffusionPolicyNet(cfg).state_dict(),
                     {"note": "random weights (test)"})
    port = free_port()
    server = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "serve", str(tmp_path / "ckpt"), "--port",
                               str(port)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.time() + 120
        while "serving" not in (server.stdout.readline() or "") and time.time() < deadline:
            assert server.poll() is None, "pcd serve exited"
        store = tmp_path / "bridge.sqlite"
        (tmp_path / "bridge.yaml").write_text(textwrap.dedent(f"""
            name: bridge_smoke
            store: {store}
            tasks: [bridge_carrot_plate]
            policies: {{served: "ws://127.0.0.1:{port}"}}
            grid: {{method: [base, pcd], alpha: [1.0], annotator: [gt], tracker: [gt]}}
            episodes: 1
            max_steps: 15
            tracking: {{wandb: "off"}}
        """))
        env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
        run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(tmp_path / "bridge.yaml")],
                             cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
        assert run.returncode == 0, (run.stdout[-2000:], run.stderr[-3000:])
        rows = sqlite3.connect(store).execute("SELECT spec, result FROM trials WHERE status='ok'").fetchall()
    finally:
        server.terminate()
        server.wait(timeout=30)
    got = {json.loads(s)["method"]: json.loads(r) for s, r in rows}
    assert set(got) == {"base", "pcd"}
    for res in got.values():
        assert res["stage"] == "substitute" and res["gripper"] == "exclusions" and res["steps"] > 0
    assert got["pcd"]["mask_failures"] < got["pcd"]["steps"]  # GT masks found the carrot and the plate


EXPERT_CHECK = """
import json, sys
from workers.runtime import ensure_render_env
ensure_render_env()
from workers.simulators.maniskill import ManiSkillSimulator
from workers.simulators.recorder import record_episode
sim = ManiSkillSimulator(sys.argv[1])
demo = record_episode(sim, 100000, noise=0.1)
print(json.dumps(None if demo is None else {"images": list(demo["images"].shape), "masks": list(demo["masks"].shape),
                                            "mask_pixels": demo["masks"].sum(axis=(0, 2, 3)).tolist(),
                                            "actions": list(demo["actions"].shape)}))
"""


@needs_assets
@pytest.mark.sim
def test_the_widowx_expert_records_a_noisy_demo_at_the_policys_size():
    """`pcd record` on a Bridge scene: the waypoint expert finishes the episode with the carrot on the plate
    under DART noise (3 mm a step), and the demo holds the frames and masks as the policy sees them (128 px),
    not SIMPLER's 640x480."""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", EXPERT_CHECK, "bridge_carrot_plate"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    demo = json.loads(run.stdout.strip().splitlines()[-1])
    assert demo is not None, "the expert failed the episode"
    assert demo["images"] == [60, 128, 128, 3] and demo["masks"] == [60, 2, 128, 128] and demo["actions"] == [60, 7]
    assert min(demo["mask_pixels"]) > 1000  # carrot and plate visible through the episode


def test_bridge_shifts_go_with_bridge_tasks_only(tmp_path):
    """A Bridge shift on a tabletop task, or a tabletop shift on a Bridge task, is refused before anything runs,
    naming the tasks and the shifts."""
    from orchestrator.config import ConfigError, load_config
    from tests.conftest import CHECKPOINT

    def config(task: str, shift: str):
        path = tmp_path / "c.yaml"
        path.write_text(f"name: c\nstore: {tmp_path}/s.sqlite\ntasks: [{task}]\npolicies: {{p: {CHECKPOINT}}}\n"
                        f"grid: {{method: [base], shift: [train, {shift}]}}\nepisodes: 1\n")
        return path

    with pytest.raises(ConfigError, match=r"\['move_near'\] take the tabletop shifts only.*bridge_dim"):
        load_config(config("move_near", "bridge_dim"))
    with pytest.raises(ConfigError, match=r"\['bridge_carrot_plate'\] take SIMPLER's Bridge shifts only.*cue_broken"):
        load_config(config("bridge_carrot_plate", "cue_broken"))


SHIFT_CHECK = """
import json
from workers.runtime import ensure_render_env
ensure_render_env()
from workers.simulators.maniskill import ManiSkillSimulator
out = {}
for shift in ("train", "bridge_distractors", "bridge_other_photo", "bridge_off_grid", "bridge_dim"):
    sim = ManiSkillSimulator("bridge_carrot_plate", shift=shift)
    obs = sim.reset(seed=0)
    env = sim.unwrapped
    out[shift] = {"source": env.objs[env.obj_names[0]].pose.p[0].tolist(), "distractors": sorted(env.distractors),
                  "photo": list(env.rgb_overlay_paths.values())[0], "mean": float(obs.images[sim.task.camera].mean()),
                  "task_objects": sorted(obs.object_ids)}
    if shift == "train":  # seed k is SIMPLER's episode k mod 24
        out["seeds"] = {k: (sim.reset(seed=k), env.objs[env.obj_names[0]].pose.p[0].tolist())[1] for k in (1, 24, 25)}
    sim.close()
print(json.dumps(out))
"""


@needs_assets
@pytest.mark.sim
def test_each_bridge_shift_changes_what_it_names():
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", SHIFT_CHECK], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    train = out["train"]
    assert train["distractors"] == [] and train["photo"].endswith("bridge_real_eval_1.png")
    assert len(out["bridge_distractors"]["distractors"]) == 2
    assert out["bridge_distractors"]["task_objects"] == ["carrot", "plate"]  # distractors are never masked
    assert out["bridge_other_photo"]["photo"].endswith("bridge_sink.png")
    assert out["bridge_other_photo"]["mean"] != train["mean"]
    assert out["bridge_off_grid"]["source"][:2] != train["source"][:2]
    assert out["bridge_dim"]["mean"] < train["mean"]
    seeds = out["seeds"]
    assert seeds["24"] == train["source"] and seeds["25"] == seeds["1"] != train["source"]


BRIDGE_STUDY = ROOT / "configs" / "studies" / "bridge.yaml"


STUDY_CHECK = """
import json, sys
from orchestrator.axes import trial_bound
from orchestrator.config import load_config
from orchestrator.grid import expand
from orchestrator.studies import STUDIES
arm = STUDIES.get("bridge").x_of
out = {}
for scale in (None, "smoke", "training_scenes", "training_scenes_ar_diffusion", "ar_diffusion"):
    cfg = load_config(sys.argv[1], scale=scale)
    specs = expand(cfg)
    out[scale or "full"] = {"study": cfg.study, "episodes": cfg.episodes, "trials": len(specs),
                            "bound": trial_bound(cfg), "arms": sorted({arm(s) for s in specs})}
print(json.dumps(out))
"""


@needs_assets
def test_the_bridge_study_validates_at_both_scales_with_every_arm():
    """The study (configs/studies/bridge.yaml): every task and family on the same seeds, the base on the training
    scenes and each Bridge shift, PCD with GT masks at alpha 0.2 and 1 and the placebo; the smoke scale keeps
    every PCD arm and one shift; the run-order scales keep the training scenes' arms (or every arm for two
    families). (A fresh process: ManiSkill fixes its asset folder when first imported.)"""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", STUDY_CHECK, str(BRIDGE_STUDY)], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    full, smoke = out["full"], out["smoke"]
    shifted = {f"base {s}" for s in ("bridge_dim", "bridge_bright", "bridge_distractors", "bridge_other_photo",
                                     "bridge_off_grid")}
    arms = {"base", *shifted, "PCD α=0.2", "PCD α=1", "PCD α=1 placebo"}
    assert full["study"] == smoke["study"] == "bridge" and full["episodes"] >= 100 and smoke["episodes"] == 1
    assert set(full["arms"]) == arms, full["arms"]
    assert full["trials"] == len(arms) * 3 * 3 * full["episodes"] <= full["bound"]  # 3 tasks x 3 families, paired
    assert set(smoke["arms"]) == arms - shifted | {"base bridge_dim"}
    pcd_arms = {"base", "PCD α=0.2", "PCD α=1", "PCD α=1 placebo"}  # the run-order scales: training scenes only
    for scale, families in (("training_scenes", 3), ("training_scenes_ar_diffusion", 2)):
        assert set(out[scale]["arms"]) == pcd_arms and out[scale]["trials"] == 4 * 3 * families * 100, out[scale]
    assert set(out["ar_diffusion"]["arms"]) == arms and out["ar_diffusion"]["trials"] == len(arms) * 3 * 2 * 100


@needs_assets
@pytest.mark.sim
@pytest.mark.ray
@pytest.mark.e2e
@pytest.mark.first
def test_the_bridge_study_runs_at_smoke_scale_and_is_reported(tmp_path, capsys, monkeypatch):
    """`pcd sweep configs/studies/bridge.yaml --scale smoke` with the shipped diffusion Bridge policy, then `pcd
    report`: every arm lands once, on the stand-in stage, and the study's table names the arms."""
    import sqlite3

    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    store = tmp_path / "bridge.sqlite"
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(BRIDGE_STUDY), "--scale", "smoke",
                          "--store", str(store), "--no-wandb"], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, (run.stdout[-2000:], run.stderr[-3000:])
    rows = sqlite3.connect(store).execute("SELECT status, result FROM trials").fetchall()
    assert len(rows) == 5 and {s for s, _ in rows} == {"ok"}
    assert all(json.loads(r)["stage"] == "substitute" for _, r in rows)
    out = subprocess.run([sys.executable, "-m", "orchestrator.cli", "report", str(store), "--out", str(tmp_path / "r")],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    md = (tmp_path / "r" / "study_bridge.md").read_text()
    for arm in ("base bridge_dim", "PCD α=0.2", "PCD α=1 placebo"):
        assert arm in md, md

    def table(*extra):  # the script, run in this process (its imports are loaded: seconds less a call)
        monkeypatch.setattr(sys, "argv", ["bridge_table.py", "--store", str(store), *extra])
        monkeypatch.setenv("MS_ASSET_DIR", str(SHARED))
        capsys.readouterr()
        runpy.run_path(str(ROOT / "scripts" / "bridge_table.py"), run_name="__main__")
        return capsys.readouterr().out

    out = table()  # scripts/bridge_table.py: the base per scene, each PCD arm paired with the base on its seed
    assert "| bridge_carrot_plate | diffusion_bridge | " in out and "(1) | " in out
    for arm in ("PCD α=0.2", "PCD α=1", "PCD α=1 placebo"):
        assert f"| bridge_carrot_plate | diffusion_bridge | {arm} | 1 |" in out, out
    shifted = out.split("Each shifted scene's base against the training scenes' base")[1]  # paired on the seed too
    assert "| bridge_carrot_plate | diffusion_bridge | bridge_dim | 1 |" in shifted and "PCD" not in shifted, out
    assert out.startswith("Episodes capped at 15 steps")  # the smoke scale's short episodes, said first
    summary = table("--summary")  # one row per task and policy: base, then each arm's paired difference
    assert "| base (seeds) | PCD α=0.2 | PCD α=1 | PCD α=1 placebo |" in summary, summary
    row = next(line for line in summary.splitlines() if line.startswith("| bridge_carrot_plate | diffusion_bridge |"))
    assert row.count("Holm p") == 3 and row.count("; 1 pairs") == 3, row
    assert "| task | policy | train (seeds) | bridge_dim |" in summary, summary
    assert out == (tmp_path / "r" / "bridge_tables.md").read_text()  # the study kind's own table, in the report
    assert summary == (tmp_path / "r" / "bridge_summary.md").read_text()
    # a trial of an earlier checkpoint under the same policy name (another trial id, no longer the sweep's) counts
    # only when asked for, named apart
    db = sqlite3.connect(store)
    cols = [c[1] for c in db.execute("PRAGMA table_info(trials)")]
    row = dict(zip(cols, db.execute("SELECT * FROM trials WHERE spec LIKE '%bridge_dim%'").fetchone(), strict=True))
    row.update(trial_id="f" * 16, spec=json.dumps({**json.loads(row["spec"]), "policy_sha": "0" * 16}))
    db.execute(f"INSERT INTO trials ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})", list(row.values()))
    db.commit()
    db.close()
    assert "@00000000" not in table()
    every = table("--every-checkpoint")
    assert "diffusion_bridge @00000000" in every


SHIFT_STUDY = ROOT / "configs" / "preregistered" / "bridge_shift.yaml"


def test_the_shift_studys_cells_are_what_the_committed_rule_selects_from_the_store():
    """#43: configs/preregistered/bridge_shift.yaml is what `scripts/bridge_shift_cells.py --write` writes from
    results/bridge.sqlite's base by the pre-registered rule (no hand edits): 28 of the 45 shift cells."""
    import yaml

    sys.path.insert(0, str(ROOT / "scripts"))
    from bridge_shift_cells import base_rates, select, study_config
    from bridge_table import by_checkpoint

    from orchestrator.store import ResultStore

    store = ResultStore(ROOT / "results" / "bridge.sqlite", readonly=True)
    results = by_checkpoint(store.results("study_bridge"), str(BRIDGE_STUDY), every=False)
    store.close()
    cells = select(base_rates(results))
    assert len(cells) == 45 and sum(c["selected"] for c in cells) == 28
    for c in cells:  # the rule, on the base alone
        assert c["selected"] == (c["rate"] >= 0.1 and c["train"] - c["rate"] >= 0.1 - 1e-12)
    policies = yaml.safe_load(BRIDGE_STUDY.read_text())["policies"]
    assert yaml.safe_load(SHIFT_STUDY.read_text()) == study_config(cells, policies)


@needs_assets
@pytest.mark.sim
@pytest.mark.ray
@pytest.mark.e2e
def test_the_shift_study_runs_at_smoke_scale_and_stores_the_mechanism(tmp_path):
    """#43's smoke scale: the base, PCD (exact, alpha 0.2) and its placebo on one shifted scene; every trial
    stores the mechanism fields (PCD trials their deviation from the base too), `pcd report` tables them, and
    scripts/bridge_shift_table.py reads the store."""
    import sqlite3

    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    store = tmp_path / "shift.sqlite"
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(SHIFT_STUDY), "--scale", "smoke",
                          "--max-steps", "20", "--store", str(store), "--no-wandb"], cwd=ROOT, env=env,
                         capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, (run.stdout[-2000:], run.stderr[-3000:])
    rows = [(json.loads(s), json.loads(r)) for s, r in
            sqlite3.connect(store).execute("SELECT spec, result FROM trials WHERE status='ok'")]
    assert len(rows) == 3 and {s["shift"] for s, _ in rows} == {"bridge_bright"}
    assert {(s["method"], s["decoder_preset"]) for s, _ in rows} == {("base", "default"), ("pcd", "exact")}
    for spec, res in rows:
        assert res["closest_gripper_m"] > 0 and res["final_target_m"] > 0 and "first_grasp_step" in res
        assert isinstance(res["held_at_end"], bool)
        pcd = spec["method"] == "pcd"
        assert (res["pcd_dev_translation_mean"] is not None) == pcd and (res["pcd_fallback_by"] is not None) == pcd
        if pcd:
            assert res["pcd_dev_translation_p90"] >= res["pcd_dev_translation_mean"] >= 0
    out = subprocess.run([sys.executable, "-m", "orchestrator.cli", "report", str(store), "--out", str(tmp_path / "r")],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    md = (tmp_path / "r" / "bridge_shift.md").read_text()
    assert "What the episodes did with the task's objects" in md and "PCD α=0.2 exact placebo" in md, md
    table = subprocess.run([sys.executable, "scripts/bridge_shift_table.py", "--store", str(store), "--mechanism"],
                           cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert table.returncode == 0, table.stderr[-3000:]
    assert "INTERIM" in table.stdout and "| PCD α=0.2 exact | 1 | 1 | 1 |" in table.stdout, table.stdout
    assert "| bridge_carrot_plate | ar_bridge | bridge_bright | base | 1 |" in table.stdout, table.stdout


RESET_HISTORY = """
import json, sys
import numpy as np
from workers.simulators.maniskill import ManiSkillSimulator

out = {}
for pcm in (True, False):
    sim = ManiSkillSimulator("bridge_carrot_plate", shift="bridge_distractors", persistent_contacts=pcm)
    actors = sim.unwrapped.scene.actors

    def poses():
        return np.concatenate([np.concatenate([a.pose.p[0].numpy(), a.pose.q[0].numpy()]) for a in actors.values()])

    sim.reset(0)
    fresh = poses()
    for _ in range(20):
        sim.step(np.array([0.01, 0, 0, 0, 0, 0, 1], np.float32))
    sim.reset(0)
    out[str(pcm)] = float(np.abs(poses() - fresh).max())
    sim.close()
print(json.dumps(out))
"""


@needs_assets
@pytest.mark.sim
def test_persistent_contacts_carry_an_episode_into_the_next_reset_and_can_be_turned_off():
    """#44.6: in a long-lived env, SIMPLER's reset (place, then settle) leaves the objects where the episode
    before it moved the contacts: 0.1 mm off a fresh env's reset on the carrot among distractors. PhysX's
    persistent contact manifolds are what carries it (enhanced determinism does not remove it); without them
    the reset is the fresh env's, bit for bit."""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", RESET_HISTORY], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    moved = json.loads(run.stdout.strip().splitlines()[-1])
    assert moved["True"] > 1e-6 and moved["False"] == 0.0, moved


OVERLAY_LEAK = """
import hashlib, json
from workers.simulators.maniskill import ManiSkillSimulator

def frame(sim):
    return hashlib.sha1(sim.reset(0).images["3rd_view_camera"].tobytes()).hexdigest()

photo = ManiSkillSimulator("bridge_carrot_plate", shift="bridge_other_photo")
seen = {"photo": [frame(photo)]}
bright = ManiSkillSimulator("bridge_carrot_plate", shift="bridge_bright")
seen["bright"] = [frame(bright)]
for later in ("bridge_other_photo", "train"):  # each built after both
    ManiSkillSimulator("bridge_carrot_plate", shift=later)
    seen["photo"].append(frame(photo))
    seen["bright"].append(frame(bright))
print(json.dumps(seen))
"""


@needs_assets
@pytest.mark.sim
def test_each_bridge_env_keeps_its_own_background_photo():
    """ManiSkill keeps the background photos on the env class, shared by every env of a process: building an
    `other_photo` env put the sink photo behind the flat-table envs already built, and building a flat-table
    env put the flat table behind the `other_photo` one. A simulator worker holds one env per scene, so the
    photo a trial saw depended on which scene its worker built last. Each env keeps its own now."""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", OVERLAY_LEAK], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    seen = json.loads(run.stdout.strip().splitlines()[-1])
    assert len(set(seen["photo"])) == 1 and len(set(seen["bright"])) == 1, seen  # whatever was built after
    assert seen["photo"][0] != seen["bright"][0]
