"""End to end through the `pcd` CLI in a subprocess: real ManiSkill episodes, the shipped policy,
GT masks, PCD decoding, a local Ray cluster, SQLite; then a re-run that has nothing left to do."""

import json
import sqlite3
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from tests.conftest import CHECKPOINT, ROOT

pytestmark = [pytest.mark.e2e, pytest.mark.sim, pytest.mark.ray]


def pcd(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.first  # minutes: started before the unit tests (the workers then end together)
def test_tiny_sweep_runs_once_and_resumes_instantly(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    store = tmp_path / "tiny.sqlite"
    cfg.write_text(textwrap.dedent(f"""
        name: tiny
        store: {store}
        tasks: [pick_cube]
        policies: {{ar_pick_cube: {CHECKPOINT}}}
        grid: {{method: [base, pcd], alpha: [1.0], annotator: [gt], tracker: [gt], inpainter: [telea]}}
        episodes: 2
        max_steps: 20
        save_frames: true
        save_traces: true
    """))
    first = pcd("sweep", str(cfg))
    assert first.returncode == 0, first.stderr[-3000:]
    assert "4 new, 0 already finished, 4 to run" in first.stdout
    table = first.stdout.split("ran 4 of 4 trials")[1].split("\n", 1)[1]
    header = [c.strip() for c in table.splitlines()[0].split("|")]
    rows = [line for line in table.splitlines() if line.startswith("| pick_cube")]
    assert [r.split("|")[header.index("method")].strip() for r in rows] == ["base", "pcd"]
    assert all(r.count("/2)") == 2 for r in rows), rows  # any-step and final-step, 2 episodes each
    rows = sqlite3.connect(store).execute("SELECT status, attempts, result FROM trials").fetchall()
    assert len(rows) == 4 and all(r[0] == "ok" and r[1] == 1 for r in rows)
    assert all('"steps": 20' in r[2] for r in rows), "episodes run to the cap (never stop at success)"
    from workers.provenance import code_version, packages_hash

    stamps = [json.loads(p) for (p,) in sqlite3.connect(store).execute("SELECT provenance FROM trials")]
    assert stamps == [{"code": code_version(), "packages": packages_hash(), "assets": None}] * 4
    frames = sorted((tmp_path / "tiny.artifacts").glob("*.npz"))
    assert len(frames) == 4
    kinds = [set(np.load(f).files) for f in frames]
    always = {"base_camera/original", "base_camera/gt_mask", "proprio", "action", "instruction"}
    assert always in kinds
    assert always | {"base_camera/mask", "base_camera/masked"} in kinds
    with np.load(next(f for f, k in zip(frames, kinds, strict=True) if len(k) == 7)) as d:
        assert d["base_camera/masked"].shape == (20, 128, 128, 3) and d["base_camera/mask"][0].any()
        assert d["base_camera/gt_mask"][0].any() and d["action"].shape == (20, 7) and d["proprio"].shape[0] == 20
    import pyarrow.parquet as pq

    traces = sorted((tmp_path / "tiny.artifacts" / "traces").glob("*.parquet"))
    assert len(traces) == 4
    steps = pq.read_table(traces[0]).to_pylist()
    assert len(steps) == 20 and [r["step"] for r in steps] == list(range(20)) and len(steps[0]["action"]) == 7

    sal = pcd("saliency", str(store), "--limit", "2")
    assert sal.returncode == 0 and "saliency for 2 episodes" in sal.stdout, sal.stderr[-2000:]
    sidecars = sorted((tmp_path / "tiny.artifacts").glob("*.saliency.json"))
    assert len(sidecars) == 2
    share = json.loads(sidecars[0].read_text())["mass_in_objects"]["original"]
    assert 0 < share < 1
    with np.load(str(sidecars[0]).replace(".json", ".npz")) as d:
        assert d["base_camera/original"].shape == (20, 128, 128)

    second = pcd("sweep", str(cfg))
    assert second.returncode == 0
    assert "0 new, 4 already finished, 0 to run" in second.stdout
    assert "ran " not in second.stdout  # nothing started: no Ray, no simulator
    assert table.strip() == second.stdout.split(f"0 to run) -> {store}")[1].strip()

    status = pcd("status", str(store))
    assert status.returncode == 0 and "4 trials: ok 4" in status.stdout


def test_several_configs_run_in_one_ray_session_on_the_same_workers(tmp_path):
    """`pcd sweep A B STAGES`: every sweep runs, each in its own store, and B's trials run on the worker process
    that ran A's (handed over with its env and loaded policy: no second Ray start or env build). STAGES runs
    Track2Mask's light stages in a sweep (box and colour-detector annotation, OpenCV tracking, Navier-Stokes
    inpainting, beta masking, a strategy, a distractor scene). A bad config anywhere in the list stops the call
    before any trial runs."""
    stores = {n: tmp_path / f"{n}.sqlite" for n in ("a", "b", "stages")}
    paths = []
    for name, method in (("a", "base"), ("b", "pcd")):
        paths.append(tmp_path / f"{name}.yaml")
        paths[-1].write_text(textwrap.dedent(f"""
            name: {name}
            store: {stores[name]}
            tasks: [pick_cube]
            policies: {{ar_pick_cube: {CHECKPOINT}}}
            grid: {{method: [{method}], alpha: [1.0]}}
            episodes: 1
            max_steps: 10
        """))
    stages = tmp_path / "stages.yaml"
    stages.write_text(textwrap.dedent(f"""
        name: stages
        store: {stores["stages"]}
        tasks: [move_near]
        policies: {{ar_pick_cube: {CHECKPOINT}}}
        grid: {{method: [pcd], alpha: [0.5], annotator: [box, color_detector], tracker: [opencv],
                inpainter: [ns], beta: [0.4], strategy: [first_then_second], shift: [distractors_few]}}
        episodes: 1
        max_steps: 15
    """))
    bad = tmp_path / "bad.yaml"
    bad.write_text(paths[0].read_text().replace("episodes: 1", "episodes: 0").replace("name: a", "name: bad"))
    refused = pcd("sweep", str(paths[0]), str(bad))
    assert refused.returncode == 2 and "episodes" in refused.stderr, refused.stderr[-2000:]
    assert not stores["a"].exists(), "nothing ran before the bad config was found"

    res = pcd("sweep", *map(str, paths), str(stages))
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.count("ran 1 of 1 trials") == 2 and "ran 2 of 2 trials" in res.stdout
    pids = {}
    for name in ("a", "b"):
        rows = sqlite3.connect(stores[name]).execute("SELECT status, result FROM trials").fetchall()
        assert [r[0] for r in rows] == ["ok"], rows
        pids[name] = json.loads(rows[0][1])["worker_pid"]
    assert pids["a"] == pids["b"]
    rows = sqlite3.connect(stores["stages"]).execute("SELECT spec, result FROM trials WHERE status='ok'").fetchall()
    assert len(rows) == 2
    for spec, result in rows:
        assert '"tracker":"opencv"' in spec and '"shift":"distractors_few"' in spec
        assert '"mask_ms"' in result and '"steps": 15' in result


def test_malformed_config_exits_2_naming_the_field_and_starts_nothing(tmp_path):
    cfg = tmp_path / "bad.yaml"
    store = tmp_path / "bad.sqlite"
    cfg.write_text(f"name: bad\nstore: {store}\ntasks: [pick_cube]\npolicies: {{p: {CHECKPOINT}}}\n"
                   "grid: {alpha: [-0.5], inpainter: [tela]}\nepisodes: 1\n")
    res = pcd("sweep", str(cfg))
    assert res.returncode == 2
    assert "field 'grid.alpha'" in res.stderr and "-0.5" in res.stderr
    assert "did you mean 'telea'" in res.stderr
    assert not store.exists()


@pytest.mark.first  # minutes: started before the unit tests (the workers then end together)
def test_weight_loading_stages_run_in_a_sweep(tmp_path):
    """SAM2 (random weights saved in its format), LaMa (a TorchScript stand-in) and Grounding DINO
    (a tiny random model) through the masker actor in a real sweep: code paths, not mask quality."""
    import torch
    from sam2.build_sam import build_sam2_video_predictor

    from tests.test_grounding_dino import build_tiny_gdino

    sam2 = build_sam2_video_predictor("configs/sam2.1/sam2.1_hiera_t.yaml", ckpt_path=None, device="cpu",
                                      hydra_overrides_extra=["++model.image_size=256"])
    torch.save({"model": sam2.state_dict()}, tmp_path / "sam2_random.pt")

    class FillGray(torch.nn.Module):
        def forward(self, image: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
            return image * (1 - mask) + 0.5 * mask

    torch.jit.script(FillGray()).save(str(tmp_path / "lama_stand_in.pt"))
    (tmp_path / "gdino").mkdir()
    gdino = build_tiny_gdino(tmp_path / "gdino")
    cfg, store = tmp_path / "weights.yaml", tmp_path / "weights.sqlite"
    cfg.write_text(textwrap.dedent(f"""
        name: weights
        store: {store}
        tasks: [pick_cube]
        policies: {{ar_pick_cube: {CHECKPOINT}}}
        subgrids:
          - {{method: [pcd], alpha: [0.5], annotator: [point], tracker: [sam2], inpainter: [lama]}}
          - {{method: [pcd], alpha: [0.5], annotator: [grounding_dino], tracker: [opencv], inpainter: [telea]}}
        masker_options:
          sam2: {{checkpoint: {tmp_path / "sam2_random.pt"}, image_size: 256}}
          lama: {{lama_path: {tmp_path / "lama_stand_in.pt"}}}
          grounding_dino: {{grounding_dino_path: {gdino}, box_threshold: 0.0, text_threshold: 0.0}}
        episodes: 1
        max_steps: 8
    """))
    res = pcd("sweep", str(cfg))
    assert res.returncode == 0, res.stderr[-3000:]
    rows = sqlite3.connect(store).execute("SELECT spec, status FROM trials").fetchall()
    assert len(rows) == 2 and all(status == "ok" for _, status in rows)
    missing = cfg.read_text().replace(str(tmp_path / "lama_stand_in.pt"), str(tmp_path / "nope.pt"))
    cfg.write_text(missing)
    bad = pcd("sweep", str(cfg))
    assert bad.returncode == 2 and "inpainter 'lama' needs masker_options.lama.lama_path" in bad.stderr


def test_a_remote_policy_served_with_the_openpi_protocol_runs_in_a_sweep(tmp_path):
    """`pcd serve`'s server (in this process, on loopback) behind a sweep's policy replica: the same
    episodes as the local checkpoint gives, since the protocol only moves the numbers."""
    from workers.policies import load_policy
    from workers.remote.server import PolicyServer, serve_in_thread

    server = PolicyServer(load_policy("ar", str(CHECKPOINT)), port=0)
    stop = serve_in_thread(server)
    try:
        rows = {}
        for name, ckpt in (("remote", f"ws://127.0.0.1:{server.port}"), ("local", CHECKPOINT)):
            cfg, store = tmp_path / f"{name}.yaml", tmp_path / f"{name}.sqlite"
            cfg.write_text(textwrap.dedent(f"""
                name: {name}
                store: {store}
                tasks: [pick_cube]
                policies: {{ar: "{ckpt}"}}
                grid: {{method: [base, pcd], alpha: [1.0]}}
                episodes: 1
                max_steps: 15
                tracking: {{wandb: "off"}}
            """))
            res = pcd("sweep", str(cfg))
            assert res.returncode == 0, res.stderr[-3000:]
            got = sqlite3.connect(store).execute("SELECT spec, result FROM trials WHERE status='ok'").fetchall()
            rows[name] = sorted((json.loads(s)["method"], json.loads(r)["success_any"], json.loads(r)["changed_dims"])
                                for s, r in got)
        assert len(rows["remote"]) == 2 and rows["remote"] == rows["local"]
    finally:
        stop()
