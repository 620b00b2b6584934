"""Two-object tasks (suite ``libero_object_pairs``): the table, its rule and the rewritten BDDL.

Fast: literal BDDL text and LIBERO's own problem files (read as text, no simulator)."""

import re
from pathlib import Path

import pytest

from glovla.constants import get_suite
from glovla.evaluation.protocol import RunConfig
from glovla.sim import TASKS, get_task
from glovla.sim.tasks import PAIR_TASKS, object_category

BDDL = """(define (problem LIBERO_Floor_Manipulation)
  (:domain robosuite)
  (:language Pick the alphabet soup and place it in the basket)
  (:objects
    alphabet_soup_1 - alphabet_soup
    basket_1 - basket
    salad_dressing_1 - salad_dressing
  )
  (:obj_of_interest
    alphabet_soup_1
    basket_1
  )
  (:goal
    (And (In alphabet_soup_1 basket_1_contain_region))
  )
)
"""


def test_pair_task_k_uses_task_ks_scene_and_states_and_adds_its_first_other_product():
    assert len(PAIR_TASKS) == 10 and [t.index for t in PAIR_TASKS] == list(range(10))
    for single, pair in zip(TASKS, PAIR_TASKS):
        assert pair.suite == "libero_object_pairs" and pair.multi and not single.multi
        assert pair.targets[0] == single.object_name and len(pair.targets) == 2
        assert pair.bddl_file == single.bddl_file and pair.init_states_file == single.init_states_file
    assert len({frozenset(t.targets) for t in PAIR_TASKS}) == 10  # ten different pairs


def test_the_second_target_is_the_first_product_after_the_basket_in_libero_s_bddl():
    from glovla.sim.libero_setup import libero_path, setup_libero

    setup_libero()
    for single, pair in zip(TASKS, PAIR_TASKS):
        text = (Path(libero_path("bddl_files")) / single.bddl_file).read_text()
        block = text[text.index("(:objects"):text.index(")", text.index("(:objects"))]
        names = re.findall(r"^\s*(\w+) - \w+", block, re.M)
        after_basket = names[names.index(single.basket_name) + 1:]
        assert pair.targets[1] == after_basket[0], single.short_name


def test_pair_names_resolve_and_read_as_libero_10_s_two_object_tasks():
    t = get_task("cream_cheese+alphabet_soup")
    assert t is get_task(t.name) is get_task(t.instruction) is PAIR_TASKS[1]
    assert t.instruction == "put both the cream cheese box and the alphabet soup in the basket"
    assert [t.grasp_instruction_for(o) for o in t.targets] == ["pick up the cream cheese", "pick up the alphabet soup"]
    with pytest.raises(KeyError, match="not a target"):
        t.grasp_instruction_for("milk_1")
    assert get_suite(t.suite).max_steps == 520  # LIBERO-10's limit
    assert object_category("bbq_sauce_1") == "bbq_sauce" and object_category("basket") == "basket"


def test_the_rewritten_goal_needs_every_target_in_the_basket():
    t = PAIR_TASKS[0]
    out = t.bddl(BDDL)
    assert "(:language put both the alphabet soup and the salad dressing in the basket)" in out
    goal = out[out.index("(:goal"):]
    assert re.sub(r"\s+", " ", goal).startswith(
        "(:goal (And (In alphabet_soup_1 basket_1_contain_region) (In salad_dressing_1 basket_1_contain_region)) )")
    interest = out[out.index("(:obj_of_interest"):out.index("(:goal")]
    assert re.findall(r"\w+_1", interest) == ["alphabet_soup_1", "salad_dressing_1", "basket_1"]
    assert out.count("(") == out.count(")")
    assert TASKS[0].bddl(BDDL) == BDDL  # a single-object task's BDDL is its own
    with pytest.raises(ValueError, match="appears 0 times"):
        t.bddl(BDDL.replace("(:goal", "(:gaol"))


def test_a_task_list_expands_pairs_and_mixes_with_single_tasks():
    tasks = RunConfig(tasks=("ketchup", "pairs")).task_list()
    assert tasks[0] is get_task("ketchup") and tasks[1:] == list(PAIR_TASKS)


def test_libero_10_s_basket_tasks_use_their_own_files_unchanged():
    from glovla.sim.libero_setup import libero_path, setup_libero
    from glovla.sim.tasks import LIBERO10_BASKET_TASKS, TASK_GROUPS

    assert TASK_GROUPS["libero10_basket"] == LIBERO10_BASKET_TASKS
    assert [t.index for t in LIBERO10_BASKET_TASKS] == [0, 1, 7]  # their places in LIBERO-10's order
    assert [t.instruction for t in LIBERO10_BASKET_TASKS] == [
        "put both the alphabet soup and the tomato sauce in the basket",
        "put both the cream cheese box and the butter in the basket",
        "put both the alphabet soup and the cream cheese box in the basket",
    ]
    setup_libero()
    for t in LIBERO10_BASKET_TASKS:
        assert t.suite == "libero_10" and t.multi and t.scene_task is None
        assert get_task(t.short_name) is get_task(t.name) is get_task(t.instruction) is t
        text = (Path(libero_path("bddl_files")) / t.bddl_file).read_text()
        assert t.bddl(text) == text  # official: nothing rewritten
        goal = text[text.index("(:goal"):]
        assert re.findall(r"\(In (\w+) basket_1_contain_region\)", goal) == list(t.targets)
        assert f"(:language {t.instruction})" in text
        assert (Path(libero_path("init_states")) / t.init_states_file).is_file()
    assert get_suite("libero_10").max_steps == 520
    with pytest.raises(KeyError, match="libero10_basket"):
        get_task("libero_10:milk+butter")
