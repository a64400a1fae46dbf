"""Sweep configs: YAML in, validated frozen values out, or an error that names file, field and value.

    name: quickstart
    store: runs/quickstart.sqlite
    tasks: [pick_cube]
    policies: {ar_pick_cube: checkpoints/ar_pick_cube}
    grid: {method: [base, pcd], alpha: [0.5, 1.0], masker: [gt], inpainter: [telea]}
    episodes: 4

Instead of ``grid``, ``subgrids: [{...}, {...}]`` declares several comparisons in one study; their
trials are unioned and shared trials (same content, same id) run once.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from orchestrator.axes import MAX_TRIALS, Grid, choice, trial_bound
from orchestrator.methods import METHODS
from orchestrator.studies import STUDIES
from workers.maskers import STAGES, weights_option
from workers.policies import POLICY_FAMILIES, check_checkpoint, checkpoint_family, checkpoint_horizon
from workers.policies.base import CheckpointError
from workers.policies.families import GUIDABLE, contract
from workers.policies.lerobot import FAMILY as LEROBOT
from workers.policies.lerobot import lerobot_info, unsampled_reason
from workers.policies.lerobot.host import LeRobotUnavailable, lerobot_python
from workers.remote import client as remote_client
from workers.remote import is_remote
from workers.runtime import PROJECT_ROOT, ensure_render_env
from workers.simulators.bridge_scenes import BRIDGE_SHIFTS
from workers.simulators.scenes import load_shift_file
from workers.simulators.tasks import load_tasks
from workers.simulators.tasks.cards import CARDS


class ConfigError(ValueError):
    """A sweep config that cannot run; the message names the file, the field and the value."""


class Batching(BaseModel):
    """Dynamic batching in each policy replica across concurrent simulator workers; max_batch 1 = off."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    max_batch: int = Field(default=8, ge=1)
    max_wait_ms: float = Field(default=2.0, ge=0)
    max_queue: int = Field(default=64, ge=1)


class Resources(BaseModel):
    """Raise ``simulators`` on bigger machines: one simulator worker holds one CPU and ~0.9 GB."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    simulators: int = Field(default=1, ge=1)
    simulator_cpus: float = Field(default=1.0, gt=0)
    policy_cpus: float = Field(default=0.5, gt=0)
    masker_cpus: float = Field(default=0.5, gt=0)
    max_attempts: int = Field(default=3, ge=1)
    recycle_after: int = Field(default=50, ge=1)
    trial_timeout_s: float = Field(default=600.0, gt=0)
    step_timeout_s: float = Field(default=120.0, gt=0)  # a simulator step longer than this kills its worker
    policy_threads: int = Field(default=1, ge=1)  # torch threads per policy replica
    # Where maskers run: "auto" (in the simulator worker unless a stage needs model weights: SAM2, LaMa,
    # Grounding DINO go to the masker actor), "worker" (always in-process), "actor" (always the actor).
    masker_placement: Literal["auto", "worker", "actor"] = "auto"
    # Where policies run: "replica" (a PolicyReplica actor per policy, batching across simulator workers:
    # for GPU nodes and clusters), "worker" (each simulator worker loads the policy: no round trip per
    # step), or "auto": "worker" for local checkpoints when the sweep runs on this machine (no RAY_ADDRESS),
    # "replica" otherwise. Measured in BENCHMARKS.md, "Throughput".
    policy_placement: Literal["auto", "worker", "replica"] = "auto"
    batching: Batching = Field(default_factory=Batching)
    # A local sweep starts Ray without its dashboard and without the API-server process Ray starts even
    # then (1-1.8 s of ray.init here, and a Python process beside the workers); true starts Ray's own
    # dashboard (port 8265; the project's is `pcd dashboard`). Clusters keep whatever they run.
    ray_dashboard: bool = False




class Tracking(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    wandb: Literal["auto", "off", "offline", "online"] = "auto"
    project: str = "pcd"


class Scale(BaseModel):
    """A named size of a study (``pcd sweep CONFIG --scale smoke``): what it changes from the full run."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    episodes: int | None = Field(default=None, ge=1)
    tasks: list[str] | None = Field(default=None, min_length=1)
    policies: list[str] | None = Field(default=None, min_length=1)  # a subset of the config's policies
    subgrids: list[int] | None = Field(default=None, min_length=1)  # indices into the config's subgrids
    shifts: list[str] | None = Field(default=None, min_length=1)  # keep only these scenes of each (sub)grid
    max_steps: int | None = Field(default=None, ge=1)  # cap every episode at this many steps (SweepConfig's)
    store: str | None = None  # default: <store>-<scale>.sqlite beside the full run's store


class SweepConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1)
    study: str | None = None  # a study kind (orchestrator/studies.py): how `pcd report` tables and plots it
    scales: dict[str, Scale] = Field(default_factory=dict)
    store: str = Field(min_length=1)
    tasks: list[str] = Field(min_length=1)
    policies: dict[str, str] = Field(min_length=1)
    grid: Grid | None = None
    subgrids: list[Grid] | None = Field(default=None, min_length=1)  # a study's several comparisons
    episodes: int = Field(ge=1)
    # Episodes end after at most this many steps (None: each task's own horizon). A smoke scale's short cut:
    # it is part of every trial's scene (id, cell, pairing), and tables show it beside the shift ("<=10 steps").
    max_steps: int | None = Field(default=None, ge=1)
    seed_base: int = Field(default=0, ge=0)
    resources: Resources = Field(default_factory=Resources)
    save_frames: bool = False  # original / mask / masked frames per episode, in <store>.artifacts/
    save_traces: bool = False  # one Parquet row per step, in <store>.artifacts/traces/
    # Options per Track2Mask unit, keyed by the unit's name, given to that unit only, e.g.
    # {sam2: {checkpoint: /models/sam2.1_hiera_tiny.pt, image_size: 512}, lama: {lama_path: /models/big-lama.pt},
    #  grounding_dino: {grounding_dino_path: /models/grounding-dino-tiny}}. Paths are not part of trial ids.
    masker_options: dict[str, dict] = Field(default_factory=dict)
    tracking: Tracking = Field(default_factory=Tracking)
    # YAML files of extra scene shifts (workers.simulators.scenes.load_shift_file), registered before the
    # grid's shift names are checked, and in every simulator worker; e.g. experiments/cue_attempts/shifts.yaml.
    shift_files: list[str] = Field(default_factory=list)

    @model_validator(mode="before")
    @classmethod
    def _load_shift_files(cls, data):
        if isinstance(data, dict) and data.get("shift_files"):
            files = data["shift_files"]
            if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
                raise ValueError("shift_files must be a list of paths to YAML files")
            for f in files:
                load_shift_file(f)
        return data

    @field_validator("name")
    @classmethod
    def _name(cls, v):
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", v):  # it becomes a file stem and a dashboard URL part
            raise ValueError("a sweep name takes letters, digits, '_', '-' and '.' only (no '/' or spaces)")
        return v

    @field_validator("store")
    @classmethod
    def _store(cls, v):
        if not v.strip():
            raise ValueError("store must be a path to an SQLite file (e.g. runs/sweep.sqlite)")
        return v

    @model_validator(mode="after")
    def _grid_size(self):
        bound = trial_bound(self)
        if bound > MAX_TRIALS:
            raise ValueError(f"the grid expands to up to {bound:,} trials, more than {MAX_TRIALS:,} in one sweep: "
                             "split it into several configs (or fewer episodes)")
        return self

    @model_validator(mode="after")
    def _subgrid_members(self):
        for i, g in enumerate(self.grids):
            for axis, known in (("tasks", self.tasks), ("policies", self.policies)):
                extra = [x for x in getattr(g, axis) or [] if x not in known]
                if extra:
                    raise ValueError(f"subgrids[{i}].{axis} names {extra}, which the config's {axis} do not hold "
                                     f"(it has: {', '.join(known)})")
        return self

    @model_validator(mode="after")
    def _one_grid_form(self):
        if self.grid is not None and self.subgrids is not None:
            raise ValueError("give either 'grid' or 'subgrids', not both")
        for g in self.grids:  # each (sub-)grid's shifts against the tasks it runs on
            grid_tasks = [t for t in self.tasks if g.tasks is None or t in g.tasks]
            fixed = [t for t in grid_tasks if not CARDS[t].shifts]
            shifted = sorted({s for s in g.shift if s != "train"})
            if fixed and shifted:
                raise ValueError(f"tasks {fixed} have no scene shifts, but the grid asks for {shifted}")
            for kind, fits in (("bridge", BRIDGE_SHIFTS.__contains__),
                               ("tabletop", lambda s: s not in BRIDGE_SHIFTS)):
                tasks = [t for t in grid_tasks if CARDS[t].shifts == kind]
                wrong = [s for s in shifted if not fits(s)]
                if tasks and wrong:
                    which = "SIMPLER's Bridge shifts" if kind == "bridge" else "the tabletop shifts"
                    raise ValueError(f"tasks {tasks} take {which} only, but the grid asks for {wrong}")
        return self

    @field_validator("study")
    @classmethod
    def _study(cls, v):
        if v is None:
            return v
        return choice(v, tuple(STUDIES.names()), "study")

    def at_scale(self, scale: str | None) -> SweepConfig:
        """This config with ``scales[scale]`` applied (None: as written, the full run)."""
        if scale is None:
            return self
        if scale not in self.scales:
            raise ValueError(f"unknown scale {scale!r} (this config has: {', '.join(self.scales) or 'none'})")
        sc = self.scales[scale]
        update: dict = {"store": sc.store or str(Path(self.store).with_name(f"{Path(self.store).stem}-{scale}.sqlite"))}
        for key in ("episodes", "max_steps"):
            if getattr(sc, key) is not None:
                update[key] = getattr(sc, key)
        if sc.tasks is not None:
            update["tasks"] = sc.tasks
        if sc.policies is not None:
            unknown = set(sc.policies) - set(self.policies)
            if unknown:
                raise ValueError(f"scale {scale!r} names policies {sorted(unknown)} that the config does not have")
            update["policies"] = {k: v for k, v in self.policies.items() if k in sc.policies}
        if sc.subgrids is not None:
            n = len(self.subgrids or [])
            if not n or any(not 0 <= i < n for i in sc.subgrids):
                raise ValueError(f"scale {scale!r} picks subgrids {sc.subgrids}, but the config has {n} (0-based)")
            update["subgrids"] = [self.subgrids[i].model_dump() for i in sc.subgrids]
        if self.subgrids and (sc.tasks is not None or sc.policies is not None):  # sub-grids keep what is left
            update["subgrids"] = _narrowed(update.get("subgrids") or [g.model_dump() for g in self.subgrids],
                                           update.get("tasks", self.tasks), update.get("policies", self.policies))
            if not update["subgrids"]:
                raise ValueError(f"scale {scale!r} leaves no sub-grid with any of its tasks and policies")
        if sc.shifts is not None:
            key = "subgrids" if self.subgrids else "grid"
            kept = [{**g, "shift": [s for s in g["shift"] if s in sc.shifts]}
                    for g in update.get("subgrids") or [g.model_dump() for g in self.grids]]
            if not all(g["shift"] for g in kept):
                raise ValueError(f"scale {scale!r} keeps shifts {sc.shifts}, which leaves a grid with no scene")
            update[key] = kept if key == "subgrids" else kept[0]
        return SweepConfig.model_validate({**self.model_dump(), **update})

    @property
    def grids(self) -> list[Grid]:
        return self.subgrids or [self.grid or Grid()]

    @field_validator("tasks")
    @classmethod
    def _tasks(cls, v):
        return [choice(t, tuple(CARDS), "task") for t in v]

    def family(self, policy: str) -> str:
        return _checkpoint_family(self.policies[policy])

    @property
    def artifacts_dir(self) -> Path:
        return Path(self.store).with_suffix(".artifacts")

    def resolve(self, base: Path) -> SweepConfig:
        """Relative store and checkpoint paths are relative to the project root."""
        def fix(p: str) -> str:
            return p if Path(p).is_absolute() or is_remote(p) else str((base / p).resolve())

        return self.model_copy(update={"store": fix(self.store),
                                       "policies": {k: fix(v) for k, v in self.policies.items()}})


def _narrowed(grids: list[dict], tasks: list[str], policies) -> list[dict]:
    """Sub-grids with their own task and policy lists cut to the scale's; those left with none are dropped."""
    out = []
    for g in grids:
        g = {**g, **{axis: [x for x in g[axis] if x in keep]
                     for axis, keep in (("tasks", tasks), ("policies", policies)) if g.get(axis) is not None}}
        if all(g.get(axis) is None or g[axis] for axis in ("tasks", "policies")):
            out.append(g)
    return out


def _format(err: ValidationError, path: Path) -> str:
    lines = [f"{path}: invalid sweep config"]
    for e in err.errors():
        field = ".".join(str(x) for x in e["loc"]) or "(top level)"
        msg = e["msg"].removeprefix("Value error, ")
        value = e.get("input")
        shown = "" if isinstance(value, dict) else f" (got {value!r})"
        lines.append(f"  field '{field}': {msg}{shown}")
    return "\n".join(lines)




def remote_metadata(uri: str) -> dict:
    """A served policy's metadata (asked once per process); an unreachable server is a ConfigError."""
    try:
        return remote_client.remote_metadata(uri)
    except remote_client.RemotePolicyError as err:
        raise ConfigError(str(err)) from err


def _checkpoint_family(checkpoint: str) -> str:
    """workers.policies.checkpoint_family, with an unreachable server reported as a config error."""
    try:
        return checkpoint_family(checkpoint)
    except remote_client.RemotePolicyError as err:
        raise ConfigError(str(err)) from err


def _check_methods(cfg: SweepConfig, path: Path) -> None:
    for g in cfg.grids:  # one sample is the policy's own decision: nothing for KDE-PM or CFG to work on
        spreadless = [m for m in g.method if METHODS.get(m).contrasts or METHODS.get(m).guides]
        if spreadless and min(g.num_samples) < 2:
            raise ConfigError(f"{path}: field 'grid.num_samples': {min(g.num_samples)} sample with method "
                              f"'{spreadless[0]}', which needs >= 2 (a spread for KDE-PM); give the one-sample base "
                              "a sub-grid of its own")
    guided = sorted({m for g in cfg.grids for m in g.method if METHODS.get(m).guides})  # CFG guides a denoiser
    for name, ckpt in cfg.policies.items():
        family = cfg.family(name)
        if is_remote(ckpt):
            if guided:
                raise ConfigError(f"{path}: field 'grid.method': '{guided[0]}' needs the denoiser (a local diffusion "
                                  f"or flow checkpoint); '{name}' is a remote policy at {ckpt}, a black box")
            masked = sorted({m for g in cfg.grids for m in g.method if METHODS.get(m).masks})
            if masked and remote_metadata(ckpt).get("sampled") is False:  # a served LeRobot ACT, say
                raise ConfigError(f"{path}: field 'grid.method': '{masked[0]}' on policy '{name}': the server at "
                                  f"{ckpt} says its policy samples no actions (metadata 'sampled': false); run "
                                  "it with method base")
            continue
        if family not in POLICY_FAMILIES:
            raise ConfigError(f"{path}: field 'policies.{name}': unknown policy family {family!r} in its config.json "
                              f"(choices: {', '.join(POLICY_FAMILIES.names())})")
        if family not in GUIDABLE and guided:
            raise ConfigError(f"{path}: field 'grid.method': '{guided[0]}' needs a {' or '.join(GUIDABLE)} policy, but "
                              f"'{name}' is a {family!r} policy (no denoiser to guide); use base or pcd")
        if family == LEROBOT:
            _check_lerobot(cfg, path, name, ckpt)


def _check_lerobot(cfg: SweepConfig, path: Path, name: str, ckpt: str) -> None:
    """A LeRobot checkpoint needs the LeRobot venv, and PCD needs a policy that samples (not ACT)."""
    try:
        lerobot_python()
    except LeRobotUnavailable as err:
        raise ConfigError(f"{path}: field 'policies.{name}': {err}") from err
    masked = sorted({m for g in cfg.grids for m in g.method if METHODS.get(m).masks})
    why = unsampled_reason(lerobot_info(ckpt))
    if masked and why:
        raise ConfigError(f"{path}: field 'grid.method': '{masked[0]}' on policy '{name}': {why}")


def _check_chunks(cfg: SweepConfig, path: Path) -> None:
    """chunk_execution runs at most a whole chunk open loop: each sample policy's horizon bounds it."""
    longest = max((k for g in cfg.grids for k in g.chunk_execution if k), default=None)
    if longest is None:
        return
    for name, ckpt in cfg.policies.items():
        if contract(cfg.family(name)) != "sample":
            continue  # a token policy decides every step (the axis sits at its off value there)
        try:
            horizon = checkpoint_horizon(ckpt)
        except remote_client.RemotePolicyError as err:
            raise ConfigError(str(err)) from err
        if horizon is not None and longest > horizon:
            raise ConfigError(f"{path}: field 'grid.chunk_execution': {longest} steps open loop, but policy "
                              f"'{name}' predicts chunks of {horizon} actions (its horizon)")


def _check_assets(cfg: SweepConfig, path: Path) -> None:
    """Tasks on downloaded ManiSkill assets (the SIMPLER ports) need them before anything runs."""
    needing = [t for t in cfg.tasks if CARDS[t].assets]
    if not needing:
        return
    ensure_render_env(reexec=False)  # MS_ASSET_DIR must be set before mani_skill is imported
    # lazy: tasks.simpler imports ManiSkill, which must see MS_ASSET_DIR (set just above) when first imported
    from workers.simulators.tasks.simpler import AssetsMissingError, check_assets

    for task in needing:
        try:
            check_assets(load_tasks().get(task))
        except AssetsMissingError as err:
            raise ConfigError(f"{path}: field 'tasks': {err}") from err


def _check_masker_needs(cfg: SweepConfig, path: Path) -> None:
    """Stages that need a user's weights must be given an existing file before anything runs."""
    opts = cfg.masker_options
    units = {n for stage in STAGES.values() for n in stage.names()}
    unknown = set(opts) - units
    if unknown:
        raise ConfigError(f"{path}: field 'masker_options': unknown units {sorted(unknown)} "
                          f"(choices: {', '.join(sorted(units))})")
    for g in cfg.grids:
        for axis in STAGES:
            for name, key in ((n, weights_option(axis, n)) for n in dict.fromkeys(getattr(g, axis)) if n):
                if key is None:
                    continue
                file = opts.get(name, {}).get(key)
                if not file or not Path(file).exists():
                    raise ConfigError(f"{path}: {axis} '{name}' needs masker_options.{name}.{key} pointing at "
                                      f"local weights (got {file!r}); nothing is downloaded")


def load_config(path: str | Path, root: Path = PROJECT_ROOT, scale: str | None = None) -> SweepConfig:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such sweep config")
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: not UTF-8 text (byte {err.object[err.start]:#04x} at offset {err.start}); "
                          "save the config as UTF-8") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {err}") from err
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: a sweep config is a YAML mapping, got {type(raw).__name__}")
    try:
        cfg = SweepConfig.model_validate(raw).at_scale(scale).resolve(root)
    except ValueError as err:
        if not isinstance(err, ValidationError):
            raise ConfigError(f"{path}: {err}") from err
        raise ConfigError(_format(err, path)) from err
    _check_masker_needs(cfg, path)
    for name, ckpt in cfg.policies.items():
        if is_remote(ckpt):
            continue  # reached (and its family read) by _check_methods
        try:
            check_checkpoint(ckpt)  # header and config, before Ray starts
        except CheckpointError as err:
            raise ConfigError(f"{path}: field 'policies.{name}': {err}") from err
    _check_methods(cfg, path)
    _check_chunks(cfg, path)
    _check_assets(cfg, path)
    return cfg
