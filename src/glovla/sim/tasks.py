"""The 10 LIBERO-Object tasks, in LIBERO's official order (task order index 0).

Each task is resolvable by index (``0``, ``"0"``), full name
(``pick_up_the_alphabet_soup_and_place_it_in_the_basket``) or short name (``alphabet_soup``).
"""

from __future__ import annotations

from dataclasses import dataclass

from glovla.constants import SuiteSpec, get_suite
from glovla.errors import UnknownNameError


@dataclass(frozen=True)
class TaskSpec:
    """One LIBERO task.

    Attributes:
        suite: suite name (a key of :data:`glovla.constants.SUITES`).
        index: position in the suite's official order.
        short_name: the target object's category, e.g. ``alphabet_soup``.
        name: LIBERO's task name (BDDL file stem).
        instruction: the language instruction ell as openpi and LeRobot use it.
        object_name: MuJoCo object name of the target (``alphabet_soup_1``).
        basket_name: MuJoCo object name of the basket (``basket_1``).
    """

    suite: str
    index: int
    short_name: str
    name: str
    instruction: str
    object_name: str
    basket_name: str

    @property
    def suite_spec(self) -> SuiteSpec:
        return get_suite(self.suite)

    @property
    def bddl_file(self) -> str:
        """BDDL file path relative to LIBERO's ``bddl_files`` root."""
        return f"{self.suite_spec.bddl_folder}/{self.name}.bddl"

    @property
    def init_states_file(self) -> str:
        """Official init-state file relative to LIBERO's ``init_files`` root (.npz in libero-pro)."""
        return f"{self.suite_spec.init_folder}/{self.name}.pruned_init.npz"

    @property
    def object_label(self) -> str:
        """Human name of the target, e.g. ``alphabet soup``."""
        return self.short_name.replace("_", " ")

    @property
    def grasp_instruction(self) -> str:
        """ell_g, the grasp phase instruction (Sec. III-A)."""
        return f"pick up the {self.object_label}"

    #: ell_p, the place phase instruction (Sec. III-A).
    place_instruction: str = "place it in the basket"


_OBJECT_ORDER = (
    "alphabet_soup",
    "cream_cheese",
    "salad_dressing",
    "bbq_sauce",
    "ketchup",
    "tomato_sauce",
    "butter",
    "milk",
    "chocolate_pudding",
    "orange_juice",
)


def _object_task(index: int, short: str) -> TaskSpec:
    name = f"pick_up_the_{short}_and_place_it_in_the_basket"
    return TaskSpec(
        suite="libero_object",
        index=index,
        short_name=short,
        name=name,
        instruction=name.replace("_", " "),
        object_name=f"{short}_1",
        basket_name="basket_1",
    )


#: The task table, in official order.
TASKS: tuple[TaskSpec, ...] = tuple(_object_task(i, s) for i, s in enumerate(_OBJECT_ORDER))


def task_names() -> list[str]:
    """Short names of all tasks, in official order."""
    return [t.short_name for t in TASKS]


def get_task(key: int | str | TaskSpec) -> TaskSpec:
    """Resolve a task by index, full name or short name.

    Raises:
        KeyError: for an unknown key; the message lists the valid names.
    """
    if isinstance(key, TaskSpec):
        return key
    if isinstance(key, int) or (isinstance(key, str) and key.strip().isdigit()):
        i = int(key)
        if 0 <= i < len(TASKS):
            return TASKS[i]
        raise UnknownNameError(f"task index {i} out of range 0..{len(TASKS) - 1}")
    k = str(key).strip()
    for t in TASKS:
        if k in (t.short_name, t.name, t.instruction):
            return t
    raise UnknownNameError(
        f"unknown task {key!r}; valid tasks: indices 0..{len(TASKS) - 1} or one of {task_names()}"
    )
