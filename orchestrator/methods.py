"""The decoding methods a trial runs, one object each: ``base``, ``pcd`` and ``cfg``.

A method owns what tells it apart, and nothing outside this module branches on a method's name:
- what it can do: contrast (decode at the trial's α), mask (needs Track2Mask's masked frames), guide (CFG's
  weight and start step). Which grid axes a method varies follows from these, in each axis's own declaration
  (orchestrator.axes: α applies where a method contrasts and sits at 0 elsewhere, the masking axes where it
  masks, the guidance axes where it guides);
- whether it is the baseline the other arms are paired against;
- its labels: the arm ("PCD"), its knob ("α=0.2", "w=1.5 k=0"), and its words in the one-line reading.

The arithmetic is the decoder's (workers.pcd: the contrast formula is written once, in
``workers.pcd.contrast``): a trial hands it the α and the guidance its method gave the trial.
"""

from __future__ import annotations

from dataclasses import dataclass

from workers.registry import Registry

METHODS: Registry = Registry("method")


@dataclass(frozen=True)
class Method:
    name: str
    arm: str  # how a table names its arms: base, PCD, CFG
    contrasts: bool = False  # decodes at the trial's alpha
    masks: bool = False  # needs the masked frames
    guides: bool = False  # classifier-free guidance: cfg_weight, cfg_start
    baseline: bool = False  # the arm every other arm is paired against, seed by seed

    def knob(self, spec) -> str:
        """The method's own knob in a few characters: "α=0.2", "w=1.5 k=0", "" for the baseline."""
        if self.contrasts:
            return f"α={spec.alpha:g}"
        return f"w={spec.cfg_weight:g} k={spec.cfg_start}" if self.guides else ""

    def knob_column(self, row: dict) -> str:
        """The console table's "alpha / cfg" column: "-", "0.2", "w=1.5 k=0"."""
        if self.contrasts:
            return f"{row['alpha']:g}"
        return f"w={row['cfg_weight']:g} k={row['cfg_start']}" if self.guides else "-"

    def words(self, spec) -> str:
        """How the one-line reading names the method: "pcd alpha 0.2", "cfg"."""
        return f"{self.name} alpha {spec.alpha:g}" if self.contrasts else self.name

    def run_key(self, c: dict) -> str:
        """A W&B chart key's method part: "/a0.2", "/w1.5k0", "" for the baseline."""
        if self.contrasts:
            return f"/a{c['alpha']:g}"
        return f"/w{c['cfg_weight']:g}k{c['cfg_start']}" if self.guides else ""


def method(name: str) -> Method:
    """The method of a trial spec, a cell row or a config (by name)."""
    return METHODS.get(name)


def method_of(spec) -> Method:
    return METHODS.get(spec.method)


def is_baseline(spec) -> bool:
    return METHODS.get(spec.method).baseline


for _m in (Method("base", "base", baseline=True),
           Method("pcd", "PCD", contrasts=True, masks=True),
           Method("cfg", "CFG", masks=True, guides=True)):
    METHODS.register(_m.name)(_m)
