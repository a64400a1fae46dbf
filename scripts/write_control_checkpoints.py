"""Write the synthetic control's checkpoints (#26): a config.json each, no weights.

    python scripts/write_control_checkpoints.py    # -> checkpoints/control_{token,sample}_pc{000,060,075}/

pi_c (the cue belief's weight) in {0, 0.6, 0.75}, sigma 0.05, the broad prior N(0, 0.6^2); every other
field is ControlConfig's default (the tabletop base camera, the expert's phases, the marker's offset).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from workers.policies.control import FAMILIES, ControlConfig, write_control_checkpoint  # noqa: E402

PI_CUE = (0.0, 0.6, 0.75)


def main() -> None:
    for family in FAMILIES:
        for pi in PI_CUE:
            out = ROOT / "checkpoints" / f"{family}_pc{round(100 * pi):03d}"
            write_control_checkpoint(out, family, ControlConfig(pi_cue=pi))
            print(out.relative_to(ROOT))


if __name__ == "__main__":
    main()
