"""The 10 LIBERO-Object tasks, in LIBERO's official order (task order index 0), and the 10
two-object tasks built on their scenes (suite ``libero_object_pairs``).

Each task is resolvable by index (``0``, ``"0"``: the LIBERO-Object tasks), full name
(``pick_up_the_alphabet_soup_and_place_it_in_the_basket``) or short name (``alphabet_soup``,
``alphabet_soup+salad_dressing``); ``pairs`` names all two-object tasks.

**Two-object tasks** (the paper's future work: "longer multi-object tasks in which the controller
must sequence multiple local VLA skills"). Pair task k takes LIBERO-Object task k's floor scene,
its 50 official init states and its target, and adds the first other product its BDDL declares
(the object after the basket in ``:objects``) as the second target; the goal is LIBERO's own
conjunction, ``(And (In a basket_1_contain_region) (In b basket_1_contain_region))``, so
LIBERO's success predicate needs both in the basket. The instruction is phrased as LIBERO-10's
two-object basket tasks are ("put both the alphabet soup and the cream cheese box in the
basket"). The step limit is LIBERO-10's (520), the official limit of those tasks.

**LIBERO-10's own two-object basket tasks** (suite ``libero_10``, names ``libero_10:<a>+<b>``;
``libero10_basket`` names all three): their official BDDL, goal, init states and step limit,
unchanged. They live in other scenes (objects on a living-room table, another camera view), so
LIBERO-Object policies meet them out of distribution.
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
        """BDDL file path relative to LIBERO's ``bddl_files`` root (the scene task's for a
        multi-object task; :meth:`bddl` then rewrites its goal)."""
        return f"{self.suite_spec.bddl_folder}/{self.scene_task or self.name}.bddl"

    @property
    def init_states_file(self) -> str:
        """Official init-state file relative to LIBERO's ``init_files`` root (.npz in libero-pro)."""
        return f"{self.suite_spec.init_folder}/{self.scene_task or self.name}.pruned_init.npz"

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
    #: every object the task puts in the basket, in the order they are taken (two-object tasks);
    #: ``()`` for a single-object task, whose one target is ``object_name``
    objects: tuple[str, ...] = ()
    #: LIBERO name of the task whose floor scene (BDDL) and official init states this task uses;
    #: ``None``: its own
    scene_task: str | None = None

    @property
    def targets(self) -> tuple[str, ...]:
        """The MuJoCo names of the objects to put in the basket, in order (one for LIBERO-Object)."""
        return self.objects or (self.object_name,)

    @property
    def multi(self) -> bool:
        """Whether the task puts more than one object in the basket."""
        return len(self.targets) > 1

    def grasp_instruction_for(self, object_name: str) -> str:
        """ell_g for one of the targets: ``pick up the <its category>``."""
        if object_name not in self.targets:
            raise UnknownNameError(f"{object_name!r} is not a target of {self.short_name}; "
                                   f"targets: {list(self.targets)}")
        return f"pick up the {object_category(object_name).replace('_', ' ')}"

    def bddl(self, source: str) -> str:
        """The task's BDDL from its scene task's text ``source``: unchanged for a task with its
        own BDDL; for a task on another task's scene the language, the objects of interest and
        the goal rewritten (LIBERO's ``In`` predicate once per target, in an ``And``)."""
        if self.scene_task is None:
            return source
        region = f"{self.basket_name}_contain_region"
        goal = "(And " + " ".join(f"(In {o} {region})" for o in self.targets) + ")"
        interest = "".join(f"\n    {o}" for o in (*self.targets, self.basket_name))
        out = _replace_block(source, "(:language", f"(:language {self.instruction})")
        out = _replace_block(out, "(:obj_of_interest", f"(:obj_of_interest{interest}\n  )")
        return _replace_block(out, "(:goal", f"(:goal\n    {goal}\n  )")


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

#: Second target of pair task k: the first product after the basket in ``:objects`` of task k's
#: BDDL (the rule of the module docstring, checked against LIBERO's files by the tests).
_SECOND = ("salad_dressing", "alphabet_soup", "ketchup", "chocolate_pudding", "bbq_sauce", "milk",
           "tomato_sauce", "cream_cheese", "orange_juice", "butter")

#: LIBERO-10's names of the products whose category name differs from their label there
_LABELS = {"cream_cheese": "cream cheese box"}


def object_category(object_name: str) -> str:
    """A LIBERO object's category from its MuJoCo name: ``alphabet_soup_1`` -> ``alphabet_soup``."""
    head, _, tail = object_name.rpartition("_")
    return head if head and tail.isdigit() else object_name


def _pair_task(index: int, first: TaskSpec, second: str) -> TaskSpec:
    a, b = first.short_name, second
    label = lambda s: _LABELS.get(s, s.replace("_", " "))  # noqa: E731
    return TaskSpec(
        suite="libero_object_pairs",
        index=index,
        short_name=f"{a}+{b}",
        name=f"put_both_the_{a}_and_the_{b}_in_the_basket",
        instruction=f"put both the {label(a)} and the {label(b)} in the basket",
        object_name=first.object_name,
        basket_name=first.basket_name,
        objects=(first.object_name, f"{b}_1"),
        scene_task=first.name,
    )


#: The two-object tasks (suite ``libero_object_pairs``), pair k on LIBERO-Object task k's scene.
PAIR_TASKS: tuple[TaskSpec, ...] = tuple(_pair_task(i, t, s) for i, (t, s) in enumerate(zip(TASKS, _SECOND)))

#: LIBERO-10's two-object basket tasks: (LIBERO name, first target, second target)
_LIBERO10_BASKET = (
    ("LIVING_ROOM_SCENE2_put_both_the_alphabet_soup_and_the_tomato_sauce_in_the_basket", "alphabet_soup",
     "tomato_sauce"),
    ("LIVING_ROOM_SCENE2_put_both_the_cream_cheese_box_and_the_butter_in_the_basket", "cream_cheese", "butter"),
    ("LIVING_ROOM_SCENE1_put_both_the_alphabet_soup_and_the_cream_cheese_box_in_the_basket", "alphabet_soup",
     "cream_cheese"),
)


def _libero10_task(index: int, name: str, a: str, b: str) -> TaskSpec:
    return TaskSpec(
        suite="libero_10",
        index=index,
        short_name=f"libero_10:{a}+{b}",
        name=name,
        instruction=name.split("_", 3)[3].replace("_", " "),  # after LIVING_ROOM_SCENEk_
        object_name=f"{a}_1",
        basket_name="basket_1",
        objects=(f"{a}_1", f"{b}_1"),
    )


#: LIBERO-10's two-object basket tasks (suite ``libero_10``; their LIBERO-10 indices 0, 1, 7).
LIBERO10_BASKET_TASKS: tuple[TaskSpec, ...] = tuple(
    _libero10_task(i, *row) for i, row in zip((0, 1, 7), _LIBERO10_BASKET))

#: Names that stand for several tasks in a task list.
TASK_GROUPS: dict[str, tuple[TaskSpec, ...]] = {"pairs": PAIR_TASKS, "libero10_basket": LIBERO10_BASKET_TASKS}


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
    for t in (*TASKS, *PAIR_TASKS, *LIBERO10_BASKET_TASKS):
        if k in (t.short_name, t.name, t.instruction):
            return t
    raise UnknownNameError(
        f"unknown task {key!r}; valid tasks: indices 0..{len(TASKS) - 1} or one of {task_names()}, "
        f"or a two-object task (one of {[t.short_name for t in PAIR_TASKS]}, or 'pairs' for all), "
        f"or one of LIBERO-10's ({[t.short_name for t in LIBERO10_BASKET_TASKS]}, 'libero10_basket' for all)"
    )


def _replace_block(text: str, head: str, new: str) -> str:
    """``text`` with the parenthesized block opened by ``head`` (it must appear once) replaced."""
    if text.count(head) != 1:
        raise ValueError(f"unexpected BDDL layout: {head!r} appears {text.count(head)} times")
    start = text.index(head)
    depth = 0
    for i in range(start, len(text)):
        depth += {"(": 1, ")": -1}.get(text[i], 0)
        if depth == 0:
            return text[:start] + new + text[i + 1:]
    raise ValueError(f"unbalanced parentheses after {head!r} in the BDDL")
