"""What a study runs: its steps (demos -> clips -> policies -> evaluation) and its cells.

A **cell** is one setting of the study (10 demos; radii (10, 20) cm; rho_o at -8 lambda) for one
method, with the policy spec and transport overrides its episodes run with; every cell is
evaluated under every condition. A **step** is one job of the existing pipeline (expert demos,
a demo subset, clip extraction, training, evaluation), named by the directory it writes under the
study's output; the runner skips a finished step and resumes an interrupted one. Plans are pure
data: :func:`build` makes one without touching the disk, so ``--dry-run`` can print it and its
estimated cost.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

from glovla.constants import CLEAN_SCENE, FULLVLA, GLOVLA

#: The conditions every study cell is evaluated under: the clean scene and the first easy
#: LIBERO-Challenge scene of each perturbation type, the same for every cell and study.
CONDITIONS = (CLEAN_SCENE, "clutter-1", "distraction-1", "obstruction-1", "illumination-1", "visual-shift-1")

#: Study names (the ``glovla study`` subcommands).
STUDIES = ("data-efficiency", "radius", "offsets", "localization")

#: Fig. 5's radius pairs (r_o, r_b), cm.
#: localization: the noisy localizer's sigma per cell, cm (``noisy:SIGMA``)
SIGMAS_CM = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)
RADIUS_PAIRS_CM = ((10, 10), (10, 15), (10, 20), (10, 25), (15, 20), (20, 20), (25, 20), (30, 20))

#: Fig. 6: per handoff parameter, its step lambda (m) and the levels (multiples of lambda).
OFFSET_LEVELS: Mapping[str, tuple[float, tuple[int, ...]]] = {
    "rho_o": (0.005, (-8, -4, -2, -1, 0, 1, 2, 4, 8)),
    "rho_b": (0.01, (-16, -8, -2, -1, 0, 1, 2, 8, 16)),
    "z_g": (0.005, (-16, -8, -2, -1, 0, 1, 2, 8, 16)),
    "z_p": (0.005, (-16, -8, -2, -1, 0, 1, 2, 8, 16)),
}

#: The horizontal offsets rho_o, rho_b are 2D; the paper sweeps one number per parameter. We
#: sweep along world x, the robot's forward axis (LIBERO's Panda stands at -x and reaches along
#: +x): the direction in which the gripper approaches the objects, which the paper names as the
#: binding one ("narrowest along the grasp-approach direction"). ``--axis y`` sweeps the other.
OFFSET_AXES = ("x", "y")

#: Data-efficiency demo counts (the paper's 10 / 30 / 50 source demos).
DEMO_COUNTS = (10, 30, 50)

#: Estimated cost on this project's 2-core machine, s (measured rates; README "Measured here"
#: and the shipped checkpoints' ``elapsed_s``): one recorded expert demo at 64 px, one training
#: step (1 thread, batch 64, two cameras), one episode per worker; a demo's background masks
#: (the robust_bg variant's masks stage, 2026-12-18: 500 demos in ~25 min on 2 workers, ~6 s each).
COST_S = {"demo": 20.0, "masks_demo": 7.0, "extract_demo": 0.3, "train_step": 0.38,
          "episode": {GLOVLA: 4.0, FULLVLA: 6.0}}


@dataclass(frozen=True)
class StudyConfig:
    """Settings of one ``glovla study`` run.

    Attributes:
        study: which study (:data:`STUDIES`).
        task: the LIBERO-Object task (the paper uses alphabet soup).
        conditions: scenes every cell is evaluated under (clean and challenge scene ids).
        runs: runs per cell and condition (init states episodes x r .. episodes x r + episodes - 1).
        episodes: episodes per run.
        policy: the policy set the offsets study evaluates (a GloVLA spec: a checkpoint directory
            with grasp/ and place/, or grasp=SPEC,place=SPEC).
        demos: a demo file to use instead of recording new ones (data-efficiency, radius); empty:
            record them with the scripted expert.
        num_demos: demos recorded (or taken from the file) for the radius study; the data-efficiency
            study takes the first 10, 30 and 50.
        train_steps: training steps per policy.
        augment: the training recipe of every policy the study trains, a preset of
            :data:`glovla.policies.vla.config.PRESETS`. A recipe that replaces backgrounds
            (``robust_bg``) adds a ``masks`` step on demos the study records; a given ``demos``
            file must carry masks already (``glovla demos masks FILE``).
        image_size: camera images of recorded demos and trained policies, pixels.
        seed: base seed of demos, training and episodes.
        axis: the axis rho_o and rho_b are swept along (x: the robot's forward axis, or y).
        params: offsets: the handoff parameters to sweep (empty: all four of Fig. 6).
        levels: offsets: the levels to run, multiples of each parameter's lambda (empty: Fig. 6's).
        pairs: radius: the (r_o, r_b) pairs to run, as ``"10,20"`` in cm (empty: Fig. 5's eight).
        demo_counts: data-efficiency: the numbers of source demos (the paper's 10, 30, 50).
        sigmas: localization: the noisy localizer's sigmas, cm (empty: 0, 0.5, 1, 2, 4, 8).
        out: output directory (resumed). The localization study also takes ``task`` ``all``
            (the ten tasks).
    """

    study: str
    task: str = "alphabet_soup"
    conditions: tuple[str, ...] = CONDITIONS
    runs: int = 1
    episodes: int = 10
    policy: str = ""
    demos: str = ""
    num_demos: int = 50
    train_steps: int = 3000
    augment: str = "robust"
    image_size: int = 64
    seed: int = 0
    axis: str = "x"
    params: tuple[str, ...] = ()
    levels: tuple[int, ...] = ()
    pairs: tuple[str, ...] = ()
    demo_counts: tuple[int, ...] = DEMO_COUNTS
    sigmas: tuple[float, ...] = ()
    out: str = ""

    def __post_init__(self):
        from glovla.policies.vla.config import get_preset
        from glovla.sim import get_task

        if self.study not in STUDIES:
            raise ValueError(f"unknown study {self.study!r}; valid: {', '.join(STUDIES)}")
        get_preset(self.augment)  # ValueError naming the presets
        if not (self.study == "localization" and self.task == "all"):
            get_task(self.task)
        if any(not (s >= 0) for s in self.sigmas):
            raise ValueError(f"sigmas must be >= 0 cm, got {self.sigmas}")
        if not self.conditions:
            raise ValueError("at least one condition (scene) is needed")
        if self.axis not in OFFSET_AXES:
            raise ValueError(f"axis must be one of {OFFSET_AXES}, got {self.axis!r}")
        for name in ("runs", "episodes", "num_demos", "train_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        unknown = [p for p in self.params if p not in OFFSET_LEVELS]
        if unknown:
            raise ValueError(f"unknown offset parameters {unknown}; valid: {list(OFFSET_LEVELS)}")
        if not self.demo_counts or min(self.demo_counts) < 1:
            raise ValueError(f"demo_counts must be >= 1, got {self.demo_counts}")
        self.radius_pairs()  # "10,20" strings parse
        if self.study == "data-efficiency" and self.num_demos < max(self.demo_counts):
            raise ValueError(f"the data-efficiency study takes the first {max(self.demo_counts)} demos; "
                             f"num_demos is {self.num_demos}")

    def tasks(self) -> list[str]:
        """The tasks every cell is evaluated on (``all``: the ten, localization study only)."""
        if self.task == "all":
            from glovla.sim import task_names

            return task_names()
        return [self.task]

    def radius_pairs(self) -> tuple[tuple[int, int], ...]:
        """The (r_o, r_b) pairs, cm."""
        if not self.pairs:
            return RADIUS_PAIRS_CM
        out = []
        for p in self.pairs:
            try:
                a, b = (int(x) for x in p.split(","))
            except ValueError:
                raise ValueError(f"radius pair {p!r}: expected R_O,R_B in cm, e.g. 10,20") from None
            if a <= 0 or b <= 0:
                raise ValueError(f"radius pair {p!r}: radii must be > 0 cm")
            out.append((a, b))
        return tuple(out)


@dataclass(frozen=True)
class Step:
    """One job of a plan. ``kind``: ``demos`` | ``masks`` | ``subset`` | ``extract`` | ``train``;
    ``dir`` is its output, relative to the study's directory (``masks``: the directory of the demo
    file it adds masks to, in place); ``args`` its arguments (JSON values)."""

    kind: str
    dir: str
    args: Mapping = field(default_factory=dict)
    cost_s: float = 0.0


@dataclass(frozen=True)
class Cell:
    """One setting of a study for one method. ``label`` names it (``{"demos": 10}``,
    ``{"r_o_cm": 10, "r_b_cm": 20}``, ``{"param": "rho_o", "level": -8}``); ``policy`` is the spec
    its episodes use (paths relative to the study's directory start with ``@/``); ``transport``
    its transport overrides and ``localizer`` its localizer spec."""

    label: Mapping
    method: str
    policy: str
    transport: Mapping = field(default_factory=dict)
    localizer: str = "privileged"

    def key(self) -> str:
        return ",".join(f"{k}={v}" for k, v in self.label.items()) + f"|{self.method}"


@dataclass(frozen=True)
class Plan:
    config: StudyConfig
    steps: tuple[Step, ...]
    cells: tuple[Cell, ...]

    @property
    def episodes(self) -> int:
        """Evaluation episodes: cells x tasks x conditions x runs x episodes."""
        c = self.config
        return len(self.cells) * len(c.tasks()) * len(c.conditions) * c.runs * c.episodes

    def eval_cost_s(self, workers: int = 1) -> float:
        c = self.config
        per_cell = len(c.tasks()) * len(c.conditions) * c.runs * c.episodes
        return sum(COST_S["episode"][cell.method] * per_cell for cell in self.cells) / max(1, workers)

    def cost_s(self, workers: int = 1) -> float:
        """Estimated seconds for the whole plan on ``workers`` workers (two trainings share 2 cores)."""
        train = sum(s.cost_s for s in self.steps if s.kind == "train") / min(2, max(1, workers))
        other = sum(s.cost_s for s in self.steps if s.kind != "train")
        return train + other + self.eval_cost_s(workers)

    def to_dict(self) -> dict:
        """``study.json``: what the report needs to lay the records out as the study's tables."""
        return {"config": asdict(self.config), "steps": [asdict(s) for s in self.steps],
                "cells": [asdict(c) for c in self.cells]}


def _recorded(c: StudyConfig, num: int) -> tuple[list[Step], str]:
    """Steps that make the demo file (recorded, or the given one) and its path (``@/``: in the
    study); with a recipe that needs masks, the step that adds them to recorded demos."""
    from glovla.policies.vla.config import get_preset

    if c.demos:
        return [], c.demos
    d = f"demos/{c.task}-n{num}-s{c.seed}-{c.image_size}px"
    path = f"@/{d}/{c.task}_demo.hdf5"
    steps = [Step("demos", d, {"task": c.task, "num": num, "image_size": c.image_size, "seed": c.seed},
                  cost_s=COST_S["demo"] * num)]
    if get_preset(c.augment).needs_masks:
        steps.append(Step("masks", d, {"demos": path}, cost_s=COST_S["masks_demo"] * num))
    return steps, path


def _extract(src: str, d: str, r_o: float, r_b: float, num: int) -> Step:
    return Step("extract", d, {"demos": src, "r_o": r_o, "r_b": r_b}, cost_s=COST_S["extract_demo"] * num)


def _train(c: StudyConfig, d: str, data: str) -> Step:
    return Step("train", d, {"data": data, "steps": c.train_steps, "seed": c.seed, "augment": c.augment},
                cost_s=COST_S["train_step"] * c.train_steps)


def _offset_value(param: str, level: int, axis: str):
    from glovla.control.transport import TransportConfig

    lam, _ = OFFSET_LEVELS[param]
    base = getattr(TransportConfig(), param)
    if isinstance(base, tuple):
        i = OFFSET_AXES.index(axis)
        return tuple(round(b + (level * lam if j == i else 0.0), 6) for j, b in enumerate(base))
    return round(base + level * lam, 6)


def build(c: StudyConfig) -> Plan:
    """The plan of study ``c.study`` (no file is read or written); raises ``ValueError`` for a
    selection that leaves no cell."""
    steps: list[Step] = []
    cells: list[Cell] = []
    if c.study == "offsets":
        if not c.policy:
            raise ValueError("the offsets study needs --policy (a GloVLA policy set)")
        seen = set()
        for param, (_, levels) in OFFSET_LEVELS.items():
            if c.params and param not in c.params:
                continue
            for level in levels:
                if c.levels and level not in c.levels:
                    continue
                value = _offset_value(param, level, c.axis)
                over = {} if level == 0 else {param: value}
                if level == 0 and "base" in seen:  # one base cell, shared by the four heatmaps
                    continue
                seen.add("base" if level == 0 else (param, level))
                label = {"param": "base" if level == 0 else param, "level": level}
                cells.append(Cell(label, GLOVLA, c.policy, over))
    elif c.study == "localization":
        if not c.policy:
            raise ValueError("the localization study needs --policy (a GloVLA policy set)")
        for sigma in c.sigmas or SIGMAS_CM:
            cells.append(Cell({"sigma_cm": sigma}, GLOVLA, c.policy, localizer=f"noisy:{sigma:g}"))
    elif c.study == "radius":
        pre, src = _recorded(c, c.num_demos)
        steps += pre
        for r_o, r_b in c.radius_pairs():
            key = f"ro{r_o}-rb{r_b}"
            steps.append(_extract(src, f"clips/{key}", r_o / 100, r_b / 100, c.num_demos))
            for role in ("grasp", "place"):
                steps.append(_train(c, f"ckpt/{key}/{role}", f"@/clips/{key}/{role}_clips.hdf5"))
            cells.append(Cell({"r_o_cm": r_o, "r_b_cm": r_b}, GLOVLA,
                              f"grasp=ckpt:@/ckpt/{key}/grasp,place=ckpt:@/ckpt/{key}/place"))
    else:  # data-efficiency
        pre, src = _recorded(c, c.num_demos)
        steps += pre
        from glovla.extraction.rules import ExtractionConfig

        r_o, r_b = ExtractionConfig().r_o, 0.30  # the shipped clips' radii (README, "The shipped policies")
        for n in c.demo_counts:
            key = f"n{n}"
            steps.append(Step("subset", f"demos/{key}", {"demos": src, "num": n}))
            demo = f"@/demos/{key}/{c.task}_demo.hdf5"
            steps.append(_extract(demo, f"clips/{key}", r_o, r_b, n))
            steps.append(_train(c, f"ckpt/{key}/full", demo))
            for role in ("grasp", "place"):
                steps.append(_train(c, f"ckpt/{key}/{role}", f"@/clips/{key}/{role}_clips.hdf5"))
            cells.append(Cell({"demos": n}, FULLVLA, f"ckpt:@/ckpt/{key}/full"))
            cells.append(Cell({"demos": n}, GLOVLA, f"grasp=ckpt:@/ckpt/{key}/grasp,place=ckpt:@/ckpt/{key}/place"))
    if not cells:
        raise ValueError(f"the selection leaves no cell of the {c.study} study (check --params / --levels / --pairs)")
    return Plan(c, tuple(steps), tuple(cells))


def resolve(text: str, out: Path) -> str:
    """``@/rel`` (inside a spec or path) -> the absolute path under the study directory ``out``."""
    return text.replace("@/", f"{Path(out).resolve()}/")


def offset_role(param: str) -> str:
    """The local policy whose handoff an offset parameter moves: ``grasp`` (rho_o, z_g) or ``place``."""
    return "grasp" if param in ("rho_o", "z_g") else "place"


def offset_prediction(cell: Cell, param: str, study_dir=None) -> str:
    """Eq. 12 for the handoff that ``param`` moves in ``cell``: ``covered`` (epsilon + ||delta|| <= r
    of the policy's clips), ``outside``, or ``-`` when the clips' radius is not known (yet)."""
    from glovla.control.transport import TransportConfig
    from glovla.evaluation.coverage import check
    from glovla.policies.factory import parse_spec

    role = offset_role(param)
    spec = cell.policy if study_dir is None else resolve(cell.policy, Path(study_dir))
    if "@/" in spec:  # a study-made policy before its directory is known
        return "-"
    try:
        cov = {c.role: c for c in check(parse_spec(GLOVLA, spec), TransportConfig(**dict(cell.transport)))}[role]
    except (ValueError, FileNotFoundError):
        return "-"
    return "-" if cov.covered is None else ("covered" if cov.covered else "outside")


def describe(plan: Plan, workers: int = 1) -> str:
    """The plan as a table, for ``--dry-run``: steps, cells and the estimated cost."""
    c = plan.config
    lines = [f"study {c.study}: task {c.task}, {len(c.conditions)} conditions ({', '.join(c.conditions)}), "
             f"{c.runs} run(s) x {c.episodes} episodes per cell and condition"]
    for i, s in enumerate(plan.steps, 1):
        what = ", ".join(f"{k}={v}" for k, v in s.args.items())
        lines.append(f"  step {i:>2}  {s.kind:<8} {s.dir:<32} {what}  (~{s.cost_s / 60:.0f} min)")
    ntask = len(c.tasks())
    tasks = f"{ntask} tasks x " if ntask > 1 else ""
    lines.append(f"  eval     {len(plan.cells)} cells x {tasks}{len(c.conditions)} conditions x {c.runs * c.episodes} "
                 f"episodes = {plan.episodes} episodes (~{plan.eval_cost_s(workers) / 60:.0f} min on {workers} "
                 f"worker(s))")
    for cell in plan.cells:
        over = ", ".join([f"{k}={v}" for k, v in cell.transport.items()]
                         + ([f"localizer={cell.localizer}"] if cell.localizer != "privileged" else []))
        pred = ""
        if c.study == "offsets" and cell.label.get("param") in OFFSET_LEVELS:  # Eq. 12, before running
            param = cell.label["param"]
            pred = f"  Eq. 12 ({offset_role(param)}): {offset_prediction(cell, param)}"
        lines.append(f"    cell {cell.key():<36} {cell.policy}" + (f"  [{over}]" if over else "") + pred)
    lines.append(f"estimated total: ~{plan.cost_s(workers) / 3600:.1f} h on {workers} worker(s) "
                 f"(2-core rates; a step already done costs nothing)")
    return "\n".join(lines)
