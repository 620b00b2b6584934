"""Constants shared across glovla: observation keys and the per-suite settings table.

Per-suite values live in one table (:data:`SUITES`), never in ``if`` chains.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from glovla.errors import UnknownNameError

# --------------------------------------------------------------------------------------------
# Observation dict keys (the interface every policy sees).
# --------------------------------------------------------------------------------------------
IMAGE = "image"  #: agentview RGB, (H, W, 3) uint8, rotated 180 deg as in openpi's LIBERO example
WRIST_IMAGE = "wrist_image"  #: eye-in-hand RGB, (H, W, 3) uint8, same orientation convention
STATE = "state"  #: (8,) float: eef position (3, m), eef axis-angle (3, rad), finger positions (2, m)
EEF_POS = "eef_pos"  #: (3,) float, m, world frame
EEF_QUAT = "eef_quat"  #: (4,) float, (x, y, z, w) as robosuite reports it
GRIPPER_QPOS = "gripper_qpos"  #: (2,) float, m, the two finger joint positions G_t
OBJECT_CENTER = "object_center"  #: (3,) float, m, target-object center c_o (c_hat_o in sim)
BASKET_CENTER = "basket_center"  #: (3,) float, m, basket center c_b (c_hat_b in sim)
PROMPT = "prompt"  #: str, the language instruction
#: (3,) float, m: the simulator's true centers c_o, c_b, kept beside a localizer's estimates (for
#: the records' localization error; controllers read OBJECT_CENTER / BASKET_CENTER only)
TRUE_OBJECT_CENTER = "true_object_center"
TRUE_BASKET_CENTER = "true_basket_center"
#: (N, 2, 3) float, m: lower and upper corners of every object's collision box except the target's
#: and the basket's (the obstacles of the clearance planner and handoff; only when one of them is on)
OBSTACLES = "obstacles"
#: (2, 3) float, m: lower and upper corners of the target's collision box (the carried extent)
OBJECT_BOUNDS = "object_bounds"
#: (2, 3) float, m: lower and upper corners of the basket's collision box (its rim is the top)
BASKET_BOUNDS = "basket_bounds"
#: Multi-object tasks only (:attr:`glovla.sim.tasks.TaskSpec.multi`): (N, 3) float, m, the centers
#: of the N targets in the task's order, and (N,) bool, whether LIBERO's ``In`` predicate of the
#: goal holds for each target now (the task's success is all of them)
TARGET_CENTERS = "target_centers"
PLACED = "placed"

PIXEL_KEYS = (IMAGE, WRIST_IMAGE)

#: Default image sizes, pixels (square images). One place for each; callers take them from here.
SIM_IMAGE_SIZE = 128  #: the simulator's cameras, and demos recorded without --image-size
POLICY_IMAGE_SIZE = 64  #: our small VLA (the shipped policies and ``glovla demo --from-scratch``)
PREVIEW_IMAGE_SIZE = 256  #: one scene's picture (``glovla challenge render --scene``)
SHEET_IMAGE_SIZE = 128  #: one cell of a contact sheet (``glovla challenge render --scenes``)
OPENPI_IMAGE_SIZE = 224  #: what openpi's LIBERO policies are served at

#: MuJoCo's asset cache per simulator process, MiB (its own default: 500). A clean LIBERO-Object
#: scene's decoded assets fill ~260 MiB; builds with 256 are as fast as with 500 and a worker ~240 MiB
#: smaller (benchmarks/worker_memory.py; 0: ~260 MiB smaller still, each build ~1.5 s dearer)
SIM_ASSET_CACHE_MB = 256

#: The two methods compared (records, CLI and tables spell them this way), and their labels.
GLOVLA = "glovla"  #: the hybrid policy: transport controller + local grasp / place policies
FULLVLA = "fullvla"  #: one policy for the whole episode
METHODS = (GLOVLA, FULLVLA)
METHOD_LABEL = {FULLVLA: "FullVLA", GLOVLA: "GloVLA"}

#: The scene id of the unperturbed task (records, CLI and the simulator spell it this way).
CLEAN_SCENE = "clean"
#: An episode's expected wall time by LIBERO-Challenge difficulty, relative to an easy scene, for
#: starting an evaluation plan's (task, scene) batches longest first (``glovla.parallel.group_batches``).
#: From the robust policies' protocol sweep, both methods, 500-621 episodes per cell
#: (docs/results/libero_challenge/records/robust/challenge.jsonl.gz: GloVLA 8.8 / 10.2 / 16.2 s,
#: FullVLA 11.7 / 16.3 / 25.2 s per episode on easy / medium / hard scenes); the clean scene and
#: scenes of other suites count as easy ones.
EPISODE_COST_BY_DIFFICULTY = {"easy": 1.0, "medium": 1.3, "hard": 2.0}

# Action layout (LIBERO OSC_POSE): 3 position deltas, 3 rotation deltas, gripper (-1 open, +1 close).
ACTION_DIM = 7
#: robosuite 1.4 OSC_POSE output scale: a unit position command moves 0.05 m, a unit rotation 0.5 rad.
OSC_POS_SCALE_M = 0.05
#: Multi-object tasks: distance between neighbouring place points in the basket, along world y, m
#: (the basket's inside is ~0.16 m square, a product ~0.07 m across; :func:`glovla.geometry.basket_slots`)
BASKET_SLOT_SPACING_M = 0.08
OSC_ROT_SCALE_RAD = 0.5

#: Local recovery's early grasp check (``TransportConfig.grasp_check = "closed"``): a grasp has
#: failed once both fingers read within this of closed (m, max_k |G_t,k|) for EMPTY_GRASP_STEPS
#: steps in a row with the object not lifted. Fingers closed on nothing read 0.5-1.6 mm; a hold
#: reads far wider (narrowest over the 500 demos of the ten tasks: bbq sauce 13.5 mm;
#: docs/results/recovery/grasp_trace.py).
EMPTY_GRASP_APERTURE_M = 0.003
EMPTY_GRASP_STEPS = 8

#: Largest mean |difference| (grey levels, 0-255) between a recorded frame and the same state
#: rendered again for background masks to count as aligned with it (``glovla demos masks``).
#: Frames of one simulator set-up agree within 2 levels across rendering profiles and texture
#: caps (``glovla.sim.textures``).
MASK_CHECK_TOL = 3.0


@dataclass(frozen=True)
class SuiteSpec:
    """Settings of one LIBERO suite, as the official evaluations (openpi, LeRobot) use them.

    Attributes:
        name: suite name as LIBERO spells it.
        bddl_folder: folder of the BDDL problem files under LIBERO's ``bddl_files``.
        init_folder: folder of the official initial states under LIBERO's ``init_files``.
        max_steps: episode step limit after warm-up (20 Hz control steps).
        warmup_steps: no-op steps run after loading an init state so objects settle.
        warmup_action: the action used during warm-up (zero motion, gripper open).
        control_hz: control frequency, Hz.
        num_init_states: official init states per task.
    """

    name: str
    bddl_folder: str
    init_folder: str
    max_steps: int
    warmup_steps: int
    warmup_action: tuple[float, ...]
    control_hz: int
    num_init_states: int


_LIBERO_OBJECT = SuiteSpec(
    name="libero_object",
    bddl_folder="libero_object",
    init_folder="libero_object",
    max_steps=280,
    warmup_steps=10,
    warmup_action=(0.0,) * 6 + (-1.0,),
    control_hz=20,
    num_init_states=50,
)

SUITES: dict[str, SuiteSpec] = {
    "libero_object": _LIBERO_OBJECT,
    # Two-object tasks on LIBERO-Object's scenes (glovla.sim.tasks): LIBERO-Object's files and
    # settings, with LIBERO-10's step limit (its two-object basket tasks are official there).
    "libero_object_pairs": dataclasses.replace(_LIBERO_OBJECT, name="libero_object_pairs", max_steps=520),
    # LIBERO-10's own two-object basket tasks (another scene: a living-room table), its files and
    # its step limit (openpi's and LeRobot's LIBERO-10 evaluations: 520)
    "libero_10": dataclasses.replace(_LIBERO_OBJECT, name="libero_10", bddl_folder="libero_10",
                                     init_folder="libero_10", max_steps=520),
}


def get_suite(name: str) -> SuiteSpec:
    """Return the :class:`SuiteSpec` called ``name``; unknown names list the valid ones."""
    try:
        return SUITES[name]
    except KeyError:
        raise UnknownNameError(f"unknown suite {name!r}; valid suites: {sorted(SUITES)}") from None
