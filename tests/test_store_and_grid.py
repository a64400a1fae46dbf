"""Specs, grid expansion, config validation and the exactly-once store."""

import contextlib
import sqlite3
import textwrap

import numpy as np
import pytest

from orchestrator.config import ConfigError, load_config
from orchestrator.grid import expand
from orchestrator.spec import TrialSpec
from orchestrator.store import ResultStore
from tests.conftest import CHECKPOINT, ROOT


def spec(**kw):
    base = dict(
        task="pick_cube",
        policy="p",
        policy_sha="abc",
        method="pcd",
        alpha=1.0,
        annotator="gt",
        tracker="gt",
        inpainter="telea",
        beta=0.0,
        strategy="all",
        decoder_preset="default",
        shift="train",
        episode=0,
        seed=0,
        family="ar",
        cfg_weight=0.0,
        cfg_start=0,
        num_samples=0,
    )
    return TrialSpec(**{**base, **kw})


def write(tmp_path, body):
    p = tmp_path / "sweep.yaml"
    p.write_text(textwrap.dedent(body))
    return p


GOOD = f"""
name: t
store: runs/t.sqlite
tasks: [pick_cube]
policies: {{ar: {CHECKPOINT}}}
grid: {{method: [base, pcd], alpha: [0.5, 1.0]}}
episodes: 3
"""


def test_trial_ids_are_content_hashes():
    assert spec().trial_id == spec().trial_id
    assert spec().trial_id != spec(alpha=0.5).trial_id
    assert TrialSpec.from_json(spec().to_json()) == spec()


def test_trial_ids_never_change_so_every_stored_trial_resumes():
    """A trial's id is a hash of its JSON: if the serialisation changed, a resumed sweep would rerun every
    stored trial under a new id. Pinned on two specs, and every trial in the committed results stores (real
    studies) must serialise back to its stored JSON and id."""
    assert spec().trial_id == "c8a835afc6daa9d0"
    knobs = spec(pcd_steps=(0, 30), plausibility=0.1, preset_version=2, decoder_preset="reference")
    assert knobs.trial_id == "99945e3c1d71c1cf" and '"pcd_steps":[0,30]' in knobs.to_json()
    assert '"keep_threshold"' not in knobs.to_json()  # an unset knob stays out of the JSON
    stores = sorted((ROOT / "results").glob("*.sqlite"))
    assert stores
    for path in stores:
        with contextlib.closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True)) as db:
            rows = db.execute("SELECT trial_id, spec FROM trials").fetchall()
        assert rows, path.name
        for trial_id, text in rows:
            got = TrialSpec.from_json(text)
            assert (got.to_json(), got.trial_id) == (text, trial_id), (path.name, trial_id)


def test_grid_collapses_base_and_pairs_seeds(tmp_path):
    specs = expand(load_config(write(tmp_path, GOOD)))
    base = [s for s in specs if s.method == "base"]
    pcd = [s for s in specs if s.method == "pcd"]
    assert len(base) == 3 and len(pcd) == 6 and len({s.trial_id for s in specs}) == 9
    assert {s.seed for s in base} == {s.seed for s in pcd} == {0, 1, 2}
    assert all(s.alpha == 0 and s.annotator is None for s in base)
    assert [s.trial_id for s in expand(load_config(write(tmp_path, GOOD)))] == [s.trial_id for s in specs]


@pytest.mark.parametrize(
    "old, new, field, words",
    [
        ("alpha: [0.5, 1.0]", "alpha: [-1]", "grid.alpha", ["-1", ">= 0"]),
        ("method: [base, pcd]", "method: [pdc]", "grid.method", ["pdc", "did you mean 'pcd'"]),
        ("tasks: [pick_cube]", "tasks: [pick_cub]", "tasks", ["pick_cub", "did you mean 'pick_cube'"]),
        ("episodes: 3", "episodes: 0", "episodes", ["0"]),
    ],
)
def test_bad_configs_name_the_file_field_and_value(tmp_path, old, new, field, words):
    with pytest.raises(ConfigError) as err:
        load_config(write(tmp_path, GOOD.replace(old, new)))
    msg = str(err.value)
    assert "sweep.yaml" in msg and f"'{field}" in msg
    for w in words:
        assert w in msg


def test_every_grid_axis_has_one_value_check():
    from orchestrator.axes import MEMBERS, Grid, grid_axes

    assert {a.name for a in grid_axes()} | set(MEMBERS) == set(Grid.model_fields)
    assert all(a.check is not None for a in grid_axes())
    assert not {a.name for a in grid_axes()} & set(MEMBERS)


def test_a_subgrid_holds_only_the_tasks_and_policies_it_names(tmp_path):
    """#43: one scene list per (task, policy) pair; a name the config does not hold is a config error, and a
    scale that narrows the config's tasks keeps only the sub-grids left with some."""
    two = GOOD.replace("tasks: [pick_cube]", "tasks: [move_near, stack_cube]").replace(
        "grid: {method: [base, pcd], alpha: [0.5, 1.0]}",
        "subgrids:\n  - {tasks: [move_near], method: [base], shift: [train, cue_broken]}\n"
        "  - {tasks: [stack_cube], method: [base], shift: [train]}\n"
        "scales: {one: {tasks: [stack_cube]}}")
    assert "subgrids" in two
    cfg = load_config(write(tmp_path, two))
    scenes = sorted({(s.task, s.shift) for s in expand(cfg)})
    assert scenes == [("move_near", "cue_broken"), ("move_near", "train"), ("stack_cube", "train")]
    assert sorted({(s.task, s.shift) for s in expand(cfg.at_scale("one"))}) == [("stack_cube", "train")]
    with pytest.raises(ConfigError, match=r"subgrids\[1\]\.tasks names \['pick_cube'\]"):
        load_config(write(tmp_path, two.replace("{tasks: [stack_cube], method", "{tasks: [pick_cube], method")))


def test_missing_checkpoint_and_unknown_keys_are_rejected(tmp_path):
    with pytest.raises(ConfigError, match="no checkpoint at"):
        load_config(write(tmp_path, GOOD.replace(str(CHECKPOINT), "/nonexistent/ckpt")))
    with pytest.raises(ConfigError, match="episdoes"):
        load_config(write(tmp_path, GOOD + "episdoes: 4\n"))
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(write(tmp_path, "name: [unclosed"))


def test_shipped_configs_validate():
    for path in (ROOT / "configs").glob("*.yaml"):
        assert expand(load_config(path))


def test_store_writes_each_trial_exactly_once(tmp_path):
    store = ResultStore(tmp_path / "s.sqlite")
    a, b = spec(), spec(seed=1, episode=1)
    assert store.register("t", [a, b]) == 2
    assert store.register("t", [a, b]) == 0
    assert store.start(a.trial_id, "w1") == 1
    assert store.finish(a.trial_id, {"success_any": True}) is True
    assert store.finish(a.trial_id, {"success_any": False}) is False  # a duplicate never overwrites
    store.fail(a.trial_id, "late error", final=True)  # nor does a late failure
    assert store.todo([a.trial_id, b.trial_id], max_attempts=3) == [b.trial_id]
    [(got_spec, got)] = store.results()
    assert got_spec == a and got == {"success_any": True}


def test_killed_driver_leaves_nothing_half_done(tmp_path):
    store = ResultStore(tmp_path / "s.sqlite")
    a = spec()
    store.register("t", [a])
    store.start(a.trial_id, "w1")  # the driver dies here
    store.close()
    again = ResultStore(tmp_path / "s.sqlite")
    assert again.release_running() == 1
    assert again.todo([a.trial_id], max_attempts=3) == [a.trial_id]


@pytest.mark.parametrize("how", ["replaced", "deleted"])
def test_a_store_replaced_under_a_sweep_stops_it_and_keeps_every_finished_trial(tmp_path, how):
    """What happened once here: `git stash` swapped the committed store in under a running sweep, and
    SQLite went on writing to the old, unlinked file. The writer now notices before its next write,
    saves what it holds (the trials finished before and after the swap) beside the store, and stops."""
    import shutil

    from orchestrator.store import StoreReplacedError

    path = tmp_path / "s.sqlite"
    store = ResultStore(path)
    a, b, c = spec(), spec(seed=1, episode=1), spec(seed=2, episode=2)
    store.register("t", [a, b, c])
    store.finish(a.trial_id, {"success_any": True})
    shutil.copy(path, tmp_path / "old.sqlite")  # the "committed" version: a pending, b and c pending
    store.finish(b.trial_id, {"success_any": False})
    if how == "replaced":
        (tmp_path / "old.sqlite").replace(path)  # a new file at the path, as git writes one
    else:
        path.unlink()
    with pytest.raises(StoreReplacedError, match="replaced or deleted while this process was writing") as err:
        store.finish(c.trial_id, {"success_any": True})
    [copy] = tmp_path.glob("s.recovered-*.sqlite")
    assert str(copy) in str(err.value)
    saved = ResultStore(copy, readonly=True)
    assert {s.trial_id: r for s, r in saved.results()} == {a.trial_id: {"success_any": True},
                                                            b.trial_id: {"success_any": False}}
    assert saved.todo([c.trial_id], max_attempts=3) == [c.trial_id]  # c was not written anywhere: it reruns
    with pytest.raises(StoreReplacedError, match=copy.name):  # every later write stops too, naming the copy
        store.start(c.trial_id, "w")
    assert list(tmp_path.glob("s.recovered-*.sqlite")) == [copy]


def test_failed_trials_retry_until_max_attempts(tmp_path):
    store = ResultStore(tmp_path / "s.sqlite")
    a = spec()
    store.register("t", [a])
    for _ in range(2):
        store.start(a.trial_id, "w")
        store.fail(a.trial_id, "boom", final=True)
    assert store.todo([a.trial_id], max_attempts=3) == [a.trial_id]
    store.start(a.trial_id, "w")
    store.fail(a.trial_id, "boom", final=True)
    assert store.todo([a.trial_id], max_attempts=3) == []


def test_a_sweep_lists_a_failed_trial_another_sweep_registered_first(tmp_path):
    store = ResultStore(tmp_path / "s.sqlite")
    a, b = spec(), spec(seed=9)
    store.register("first", [a])
    store.start(a.trial_id, "w")
    store.fail(a.trial_id, "boom", final=True)
    store.register("second", [a, b])  # a is shared, not copied: it stays registered by "first"
    assert [t for t, _, _ in store.failures("second")] == [a.trial_id]
    assert store.counts("second") == {"failed": 1, "pending": 1}
    assert store.counts("first") == {"failed": 1}
    assert store.sweep_names() == ["first", "second"]


def test_the_exit_code_table_0_1_and_130(tmp_path):
    """README: 0 every trial finished, 1 some failed (also when a resumed sweep skips a trial whose retries an
    earlier run spent), 130 interrupted. Exit 2 (bad input) is tested where each input is checked
    (tests/test_bad_input.py, test_e2e.py)."""
    from orchestrator.sweep import exit_status

    store = ResultStore(tmp_path / "s.sqlite")
    a, b = spec(), spec(seed=9)
    store.register("t", [a, b])
    ids = [a.trial_id, b.trial_id]
    store.start(a.trial_id, "w")
    store.finish(a.trial_id, {"success_any": True})
    store.start(b.trial_id, "w")
    store.fail(b.trial_id, "boom", final=True)
    assert exit_status(store, ids, interrupted=False) == 1
    assert exit_status(store, [a.trial_id], interrupted=False) == 0
    assert exit_status(store, ids, interrupted=True) == 130
    assert exit_status(store, ids, interrupted=True, stop_status=143) == 143  # SIGTERM
    store.fail(a.trial_id, "late", final=True)  # a finished trial stays finished
    assert exit_status(store, [a.trial_id], interrupted=False) == 0


def test_readers_open_the_store_read_only(tmp_path):
    store = ResultStore(tmp_path / "s.sqlite")
    store.register("t", [spec()])
    reader = ResultStore(tmp_path / "s.sqlite", readonly=True)
    assert reader.counts()["pending"] == 1
    with pytest.raises(sqlite3.OperationalError):
        reader.register("t", [spec(seed=9)])
    with pytest.raises(FileNotFoundError):
        ResultStore(tmp_path / "missing.sqlite", readonly=True)


def test_subgrids_union_and_share_trials(tmp_path):
    body = GOOD.replace(
        "grid: {method: [base, pcd], alpha: [0.5, 1.0]}",
        "subgrids:\n  - {method: [base, pcd], alpha: [1.0]}\n  - {method: [pcd], alpha: [0.5, 1.0]}",
    )
    specs = expand(load_config(write(tmp_path, body)))
    assert len(specs) == 9  # base 3 + pcd a=1.0 3 (shared by both sub-grids) + pcd a=0.5 3
    with pytest.raises(ConfigError, match="not both"):
        load_config(write(tmp_path, body + "grid: {method: [base]}\n"))


def test_every_registered_task_has_a_card_and_every_card_a_task():
    """The config is validated from the task cards (no simulator import); a task reads its own card."""
    from workers.simulators.tasks import load_tasks
    from workers.simulators.tasks.cards import CARDS

    tasks = load_tasks()
    assert set(tasks.names()) == set(CARDS)
    assert {n for n in tasks.names() if tasks.get(n).needs_assets} == {n for n, c in CARDS.items() if c.assets}


def test_shift_axis_is_validated(tmp_path):
    body = GOOD.replace("alpha: [0.5, 1.0]}", "alpha: [1.0], shift: [train, dimm]}")
    with pytest.raises(ConfigError, match="did you mean 'dim'"):
        load_config(write(tmp_path, body))
    body = GOOD.replace("alpha: [0.5, 1.0]}", "alpha: [1.0], shift: [dim]}")
    with pytest.raises(ConfigError, match="no scene shifts"):
        load_config(write(tmp_path, body))
    ok = GOOD.replace("tasks: [pick_cube]", "tasks: [put_on_plate]").replace(
        "alpha: [0.5, 1.0]}", "alpha: [1.0], shift: [train, dim]}"
    )
    specs = expand(load_config(write(tmp_path, ok)))
    assert {s.shift for s in specs} == {"train", "dim"} and len(specs) == 12


def test_cfg_needs_a_sample_based_policy(tmp_path):
    body = GOOD.replace("method: [base, pcd]", "method: [base, cfg]")
    with pytest.raises(ConfigError, match="'cfg' needs a diffusion or flow policy"):
        load_config(write(tmp_path, body))


def test_a_task_whose_assets_are_missing_is_a_config_error(tmp_path):
    body = GOOD.replace("tasks: [pick_cube]", "tasks: [bridge_carrot_plate]").replace(
        "grid: {method: [base, pcd], alpha: [0.5, 1.0]}", "grid: {method: [base]}")
    with pytest.raises(ConfigError, match="field 'tasks'.*bridge_v2_real2sim|field 'tasks'.*widowx250s"):
        load_config(write(tmp_path, body))


def test_sweeps_run_episode_major_so_a_stopped_sweep_leaves_balanced_cells():
    from orchestrator.sweep import run_order

    cfg = load_config(ROOT / "experiments" / "cue_attempts" / "configs" / "multitask_main.yaml", scale="diffusion_gt")
    specs = {s.trial_id: s for s in expand(cfg)}
    order = run_order(specs)
    assert sorted(order) == sorted(specs)
    first = [specs[t] for t in order[:16]]  # two rounds of the 8 cells
    assert {s.episode for s in first} == {0, 1}
    assert len({s.cell for s in first}) == 8


def test_a_dry_run_piped_into_head_ends_without_a_traceback():
    import subprocess
    import sys

    # `head -n 0` exits before the CLI writes anything: every write then meets a closed pipe
    cmd = f"{sys.executable} -m orchestrator.cli sweep configs/studies/decoder.yaml --dry-run | head -n 0"
    run = subprocess.run(cmd, shell=True, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.stderr == "", run.stderr


def test_a_replaced_checkpoint_is_never_pooled_paired_or_shown_as_unfinished(tmp_path):
    """A study whose checkpoint was replaced keeps the old weights' trials, outside every sweep: the
    store-wide views (status, the pooled page) leave them out and count them apart, and where both
    weights' trials are tabled together they are two cells, each paired only with its own base."""
    from orchestrator.report.cells import pooled_by_alpha, summarise
    from orchestrator.sweep import status_report
    from tests.fixture_store import result

    def arms(sha):
        return ([spec(policy_sha=sha, method="base", annotator=None, tracker=None, inpainter=None, strategy=None,
                      seed=k, episode=k) for k in range(4)],
                [spec(policy_sha=sha, seed=k, episode=k) for k in range(4)])

    store = ResultStore(tmp_path / "s.sqlite")
    old_base, old_pcd = arms("old")
    store.register("study", old_base + old_pcd)
    for s in old_base[:2] + old_pcd[:2]:  # the old weights: base fails, PCD succeeds, on seeds 0 and 1
        store.finish(s.trial_id, result(s.method == "pcd"))
    new_base, new_pcd = arms("new")
    store.register("study", new_base + new_pcd)
    store.record_sweep("study", None, "{}", [s.trial_id for s in new_base + new_pcd])  # the config as it is now
    for s in new_base + new_pcd:  # the new weights: base succeeds, PCD fails, everywhere
        store.finish(s.trial_id, result(s.method == "base"))

    assert store.counts(current=True) == {"ok": 8} and store.outside() == {"ok": 4, "pending": 4}
    assert len(store.results(current=True)) == 8 and len(store.results()) == 12
    text = status_report(tmp_path / "s.sqlite")
    assert "s.sqlite: 8 trials: ok 8\n" in text and "and 8 that no sweep's config holds" in text
    assert "ok 4, pending 4" in text and "@" not in text  # one checkpoint tabled, so no label needs its hash
    (pooled,) = pooled_by_alpha(store.results(current=True))
    assert (pooled["pairs"], pooled["diff"]) == (4, -1.0)

    rows = summarise(store.results())  # both weights' trials: two cells a method, never pooled
    by = {(r["policy_label"], r["method"]): r for r in rows}
    assert set(by) == {("p @old", "base"), ("p @old", "pcd"), ("p @new", "base"), ("p @new", "pcd")}
    assert by["p @new", "pcd"]["any_step"]["n"] == 4 and by["p @old", "pcd"]["any_step"]["n"] == 2
    (pooled_all,) = pooled_by_alpha(store.results())
    assert (pooled_all["pairs"], pooled_all["b"], pooled_all["c"]) == (6, 4, 2)  # old: 2 won; new: 4 lost
    store.close()


def test_an_episode_cap_is_part_of_each_trials_scene_and_a_scale_sets_it(tmp_path):
    """``max_steps`` (a smoke scale's short cut) enters every trial's id, cell and pairing, so a capped trial never
    pools or pairs with a full-horizon one; unset, every id is what it was; tables show it beside the shift."""
    from orchestrator.report.cells import summarise
    from orchestrator.report.tables import csv_text, format_table, markdown
    from orchestrator.studies import STUDIES
    from tests.fixture_store import result

    capped = GOOD + "max_steps: 10\nscales: {quick: {max_steps: 4, episodes: 1}}\n"
    full, cut = expand(load_config(write(tmp_path, GOOD))), expand(load_config(write(tmp_path, capped)))
    assert all(s.max_steps is None and '"max_steps"' not in s.to_json() for s in full)
    assert {s.max_steps for s in cut} == {10} and not {s.trial_id for s in full} & {s.trial_id for s in cut}
    assert {s.pairing for s in full}.isdisjoint({s.pairing for s in cut})
    assert {s.cell for s in full}.isdisjoint({s.cell for s in cut})
    quick = expand(load_config(write(tmp_path, capped), scale="quick"))
    assert {s.max_steps for s in quick} == {4} and {s.episode for s in quick} == {0}
    main = STUDIES.get("main")

    def data(specs):
        return {"name": "t", "study": "main", "title": main.title, "x_label": main.x_label,
                "rows": summarise([(s, result(True)) for s in specs])}
    assert "train (<=10 steps)" in markdown(data(cut)) and "train (<=10 steps)" in format_table(data(cut)["rows"])
    assert csv_text(data(cut)).splitlines()[0].count("max_steps") == 1
    assert "max_steps" not in csv_text(data(full)).splitlines()[0] and "steps)" not in markdown(data(full))
    with pytest.raises(ConfigError, match="max_steps"):
        load_config(write(tmp_path, GOOD + "max_steps: 0\n"))


def test_chunk_execution_is_a_sample_policys_scene_axis_bounded_by_its_horizon(tmp_path):
    """chunk_execution (actions run open loop per decision) enters a sample policy's trials' ids, cells and
    pairing, for every method, so a PCD trial pairs with the base trial that ran its chunks alike; a token
    policy's trials sit at its off value (no repeats); 1 is the unset default (ids unchanged); a chunk longer
    than the policy's horizon, and a value below 1, are config errors naming the field."""
    from orchestrator.report.cells import summarise
    from orchestrator.report.tables import markdown
    from orchestrator.studies import STUDIES
    from tests.fixture_store import result

    diffusion = ROOT / "checkpoints" / "diffusion_multitask"
    body = GOOD.replace(f"policies: {{ar: {CHECKPOINT}}}", f"policies: {{ar: {CHECKPOINT}, dp: {diffusion}}}")
    chunked = body.replace("alpha: [0.5, 1.0]}", "alpha: [1.0], chunk_execution: [1, 4]}")
    specs = expand(load_config(write(tmp_path, chunked)))
    by = {(s.policy, s.method, s.chunk_execution) for s in specs}
    assert by == {("ar", "base", None), ("ar", "pcd", None), ("dp", "base", None), ("dp", "pcd", None),
                  ("dp", "base", 4), ("dp", "pcd", 4)}
    assert len(specs) == len({s.trial_id for s in specs}) == 6 * 3
    plain = expand(load_config(write(tmp_path, body.replace("alpha: [0.5, 1.0]}", "alpha: [1.0]}"))))
    plain = {s.trial_id for s in plain}
    assert {s.trial_id for s in specs if s.chunk_execution is None} == plain  # 1 is the unset default
    bases = {s.pairing: s for s in specs if s.method == "base"}
    for s in specs:
        if s.method == "pcd":
            assert bases[s.pairing].chunk_execution == s.chunk_execution
    main = STUDIES.get("main")
    rows = summarise([(s, result(True)) for s in specs])
    text = markdown({"name": "t", "study": "main", "title": main.title, "x_label": main.x_label, "rows": rows})
    assert "train (4 steps open loop)" in text
    with pytest.raises(ConfigError, match=r"grid.chunk_execution': 5 steps open loop, but policy 'dp' predicts "
                                          r"chunks of 4 actions"):
        load_config(write(tmp_path, chunked.replace("[1, 4]", "[5]")))
    with pytest.raises(ConfigError, match="chunk_execution must be a whole number of steps >= 1"):
        load_config(write(tmp_path, chunked.replace("[1, 4]", "[0]")))


def test_the_bridge_tables_never_pool_trials_of_another_episode_cap_or_chunk_execution():
    """The Bridge study's own tables pair on (task, policy, seed): trials of another max_steps or chunk_execution
    get tables of their own, each headed by what it ran, and a store of one such group reads as before."""
    from orchestrator.report.study_reports.bridge import render
    from tests.fixture_store import result

    def base(seed, won, **kw):
        return spec(method="base", alpha=0.0, annotator=None, tracker=None, inpainter=None, seed=seed, episode=seed,
                    **kw), result(won)

    full = [base(i, True) for i in range(4)]
    capped = [base(i, False, max_steps=10) for i in range(4)]
    chunked = [base(i, i < 2, chunk_execution=4) for i in range(4)]
    alone = render(full)["bridge_tables.md"]
    assert "capped" not in alone and "open loop" not in alone and "| 100% [51, 100] (4) |" in alone
    blocks = render(full + capped + chunked)["bridge_tables.md"].split("Base success (any-step")
    # in order: the full episodes, the chunked, the capped; each group's note closes the block before it
    assert len(blocks) == 4 and "| 100% [" in blocks[1] and "| 50% [" in blocks[2] and "| 0% [" in blocks[3]
    assert blocks[1].rstrip().endswith("runs 4 steps open loop (chunk_execution).")
    assert blocks[2].rstrip().endswith("capped at 10 steps (the config's max_steps), not the tasks' horizons.")
    assert render(capped)["bridge_summary.md"].startswith("Episodes capped at 10 steps")


def test_the_rollout_runs_a_planned_chunk_open_loop_and_masks_every_frame():
    from tests.test_decoder_axes import _Sim
    from workers.rollout import EpisodeSpec, rollout

    class Planner:
        calls: list[int] = []

        def act(self, obs, masked, instruction, decoder):
            self.calls.append(obs.step)
            plan = [(np.full(4, k, np.float32), {"policy_ms": 0.0, "changed_dims": 0}) for k in (1, 2)]
            return np.zeros(4, np.float32), {"policy_ms": 1.0, "changed_dims": 0, "planned": plan}

    class Counting:
        def __init__(self):
            self.frames = 0

        def reset(self, obs, instruction, objects):
            pass

        def mask(self, obs):
            from types import SimpleNamespace
            self.frames += 1
            return SimpleNamespace(ok=True, masked=obs, masks=None, timings={})

    agent, masker = Planner(), Counting()
    res = rollout(_Sim(), agent, masker, EpisodeSpec(seed=0, decoder=None, keep_frames=False, keep_trace=True))
    assert agent.calls == [0, 3] and masker.frames == res.steps == 6
    assert [row["action"][0] for row in res.trace] == [0, 1, 2, 0, 1, 2]


def test_the_rollout_stops_at_the_episode_cap():
    from tests.test_decoder_axes import _Agent, _Sim
    from workers.rollout import EpisodeSpec, rollout

    assert rollout(_Sim(), _Agent(), None, EpisodeSpec(seed=0, decoder=None)).steps == 6
    assert rollout(_Sim(), _Agent(), None, EpisodeSpec(seed=0, decoder=None, max_steps=2)).steps == 2
