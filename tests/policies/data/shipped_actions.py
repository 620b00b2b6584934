"""The probe that pins the shipped checkpoints' actions (``shipped_actions_v1.json``).

``python tests/policies/data/shipped_actions.py [ROOT]`` writes the grasp, place and full
policies' action chunks on :func:`probe_obs` (ROOT: default the shipped ``libero_object`` set).
Run it with the revision that trained a new set, when the set is replaced; the test then checks
that later revisions load the checkpoints and act the same.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SHIPPED = HERE.parents[2] / "src/glovla/assets/policies/libero_object"
ROLES = ("grasp", "place", "full")


def probe_obs() -> dict:
    """A fixed observation: two 64 x 64 RGB images of seeded noise, an 8D state, a prompt."""
    rng = np.random.default_rng(0)
    return {"image": rng.integers(0, 256, (64, 64, 3), dtype=np.uint8),
            "wrist_image": rng.integers(0, 256, (64, 64, 3), dtype=np.uint8),
            "state": np.array([-0.1, 0.2, 1.0, 3.0, 0.1, -0.2, 0.03, -0.03]), "prompt": "pick up the ketchup"}


def actions(root: Path = SHIPPED) -> dict[str, list]:
    """Each role's (H, 7) action chunk on the probe, as nested lists."""
    from glovla.policies.vla.policy import SmallVLAPolicy

    return {role: np.asarray(SmallVLAPolicy(Path(root) / role).infer(probe_obs())["actions"]).tolist()
            for role in ROLES}


if __name__ == "__main__":
    out = HERE / "shipped_actions_v1.json"
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(actions(Path(sys.argv[1]) if len(sys.argv) > 1 else SHIPPED)))
    os.replace(tmp, out)
    print(f"wrote {out}")
