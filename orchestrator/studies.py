"""Study kinds: how `pcd report` and the dashboard table and plot a sweep (its config's ``study``).

A study names the axis it varies (``x``: a TrialSpec field, or a function of the spec), what makes a
separate series (``series``), and the plot: ``line`` (x is numeric: a curve with its 95% CI band) or
``bars`` (grouped bars with CI whiskers). Base trials join each series as its reference (the base
rate is drawn as a dashed line, gains and paired tests are computed against it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from orchestrator.methods import is_baseline, method_of
from orchestrator.prediction import control_predicted
from orchestrator.spec import decoder_knobs
from workers.registry import Registry

STUDIES: Registry = Registry("study")


@dataclass(frozen=True)
class Study:
    title: str
    x: str | Callable  # a TrialSpec field, or spec -> label
    x_label: str
    plot: str = "bars"  # bars | line | overhead
    series: tuple[str, ...] = ("policy",)
    note: str = ""
    predict: Callable | None = None  # (spec, sweep config) -> the committed prediction of the cell's success


    def x_of(self, spec) -> object:
        return self.x(spec) if callable(self.x) else getattr(spec, self.x)


def _annotation(spec) -> str:
    m = method_of(spec)
    return f"{m.arm}-{spec.annotator}" if m.masks else m.arm


def _cfg_arm(spec) -> str:
    m = method_of(spec)
    return f"{m.arm} k={spec.cfg_start}" if m.guides else m.arm


def _register(name: str, study: Study) -> None:
    STUDIES.register(name)(study)


def study_kind(name: str | None) -> Study:
    """The study a sweep was recorded as; one this version does not know (a store written by a newer or
    a patched version) is tabled as the main table, and says so, instead of failing the report."""
    name = name or "main"
    if name in STUDIES.names():
        return STUDIES.get(name)
    main = STUDIES.get("main")
    return Study(f"{name} (a study kind this version does not know; tabled as the main table)", main.x,
                 main.x_label, series=main.series)


def sweep_title(sweep: dict) -> str:
    """A sweep's page title: its study's, or for a sweep with no study kind (the quickstart, a user's own
    grid) the grid it ran, from its recorded config: "quickstart: pick_cube; ar_pick_cube; base, pcd; ..."."""
    if sweep.get("study"):
        return study_kind(sweep["study"]).title
    cfg = sweep.get("config") or {}
    grids = cfg.get("subgrids") or [cfg.get("grid") or {}]

    def values(axis: str) -> str:
        seen = [v for g in grids for v in g.get(axis, [])]
        return ", ".join(dict.fromkeys(f"{v:g}" if isinstance(v, float) else str(v) for v in seen))

    parts = [", ".join(cfg.get("tasks", [])), ", ".join(cfg.get("policies", {}))]
    parts += [f"{label} {values(axis)}" for axis, label in (("method", "method"), ("alpha", "alpha"),
                                                          ("annotator", "annotator"), ("shift", "scenes"))
              if values(axis)]
    return f"{sweep['name']}: " + "; ".join(p for p in parts if p)


def setting(spec) -> str:
    """The knobs of a cell in a few characters: alpha or guidance, masker stages, beta, strategy."""
    m = method_of(spec)
    if m.baseline:
        return "-"
    knob = m.knob(spec)
    knobs = decoder_knobs(spec)
    extra = "".join([f" β={spec.beta:g}" if spec.beta else "", f" {spec.strategy}" if spec.strategy != "all" else "",
                     f" {knobs}" if knobs != "-" else ""])
    return f"{knob} {spec.annotator}+{spec.tracker}+{spec.inpainter}{extra}"


_register("main", Study("Main table: base vs PCD with point, box and detector annotation", _annotation,
                        "annotation", series=("task", "policy")))
_register("alpha", Study("alpha ablation", "alpha", "alpha", plot="line", series=("task", "shift", "policy")))
_register("detectors", Study("Detectors (first-frame annotation)", "annotator", "annotator"))
_register("inpainters", Study("Inpainters", "inpainter", "inpainter"))
_register("cfg", Study("CFG vs PCD, and CFG's starting step", _cfg_arm, "method"))
_register("beta", Study("beta-masking (share of the mask left out)", "beta", "beta", plot="line",
                       series=("task", "shift", "policy")))
_register("multi_object", Study("Multi-object masking strategies", "strategy", "strategy"))
_register("distractors", Study("Distractors", "shift", "scene", series=("policy", "method")))
_register("shifts", Study("Shift factors vs the training scenes", "shift", "scene", series=("policy", "method")))
_register("multiview", Study("Single-view vs multi-view (base + wrist camera) policies", "policy", "policy",
                             series=("method",)))
def _pcd_arm(spec, alpha: bool = True, strategy: bool = False) -> str:
    """An arm's label: base (or the method), else PCD with its alpha, masking strategy and decoder knobs as
    the study asks, and "placebo" for the placebo mask."""
    m = method_of(spec)
    if not m.contrasts:
        return spec.method
    knobs = decoder_knobs(spec)
    parts = [m.arm, m.knob(spec) if alpha else "", spec.strategy if strategy else "",
             "" if knobs == "-" else knobs, "placebo" if spec.annotator == "placebo" else ""]
    return " ".join(p for p in parts if p)


def _decoder_arm(spec) -> str:
    return _pcd_arm(spec, alpha=False)


_register("decoder", Study("The decoder's knobs, each varied alone (with the reference preset and the placebo)",
                           _decoder_arm, "decoder", series=("task", "policy")))
_register("overhead", Study("Computational overhead per decision", "method", "method", plot="overhead"))


def _control_predicted(spec, config: dict) -> float | None:

    return control_predicted(spec, config)


def _control_arm(spec) -> str:
    """The positive control's arms: base, or PCD's alpha, masking strategy and decoder knob."""
    return _pcd_arm(spec, strategy=True)


_register("positive_control", Study("The positive control: a policy whose reliance on object and cue is known "
                                    "(prediction: docs/positive_control_prediction.md)", _control_arm, "arm",
                                    series=("task", "policy"), predict=_control_predicted))



def _preregistered_arm(spec) -> str:
    """The pre-registered test's arms: base (on the training and the cue-broken scenes), PCD at the
    paper's alpha, the one targeted variant and the placebo mask with that variant."""
    return _pcd_arm(spec)


def _bridge_arm(spec) -> str:
    """The Bridge study's arms: the base on each scene (training or a Bridge shift), PCD's alpha, the
    placebo."""
    if is_baseline(spec):
        return "base" if spec.shift == "train" else f"base {spec.shift}"
    return _pcd_arm(spec)


_register("bridge", Study("SIMPLER Bridge (WidowX, real photo): base on the training and shifted scenes, PCD with GT "
                          "masks and the placebo", _bridge_arm, "arm", series=("task", "policy")))


_register("bridge_shift", Study("PCD under SIMPLER's Bridge scene shifts (configs/preregistered/bridge_shift.md): "
                                "base, PCD and its placebo on each shifted scene, paired on seeds", _pcd_arm, "arm",
                                series=("task", "shift", "policy")))


_register("preregistered", Study("The pre-registered test (configs/preregistered/README.md): base vs PCD on "
                                 "cue-broken scenes, paired, Holm over the arms", _preregistered_arm, "arm",
                                 series=("task", "policy")))
