import pytest

from glovla.constants import SUITES, get_suite
from glovla.sim import TASKS, get_task, task_names


def test_ten_tasks_in_official_order():
    assert len(TASKS) == 10
    assert task_names()[:3] == ["alphabet_soup", "cream_cheese", "salad_dressing"]
    assert task_names()[-1] == "orange_juice"
    assert [t.index for t in TASKS] == list(range(10))


def test_lookup_by_index_full_name_and_short_name_agree():
    full = "pick_up_the_ketchup_and_place_it_in_the_basket"
    assert get_task(4) is get_task("4") is get_task("ketchup") is get_task(full)
    t = get_task("ketchup")
    assert t.instruction == "pick up the ketchup and place it in the basket"
    assert t.object_name == "ketchup_1" and t.basket_name == "basket_1"
    assert t.init_states_file == f"libero_object/{full}.pruned_init.npz"


def test_phase_instructions():
    t = get_task("bbq_sauce")
    assert t.grasp_instruction == "pick up the bbq sauce"
    assert t.place_instruction == "place it in the basket"


def test_unknown_task_lists_valid_names():
    with pytest.raises(KeyError) as e:
        get_task("mustard")
    assert "alphabet_soup" in str(e.value) and "orange_juice" in str(e.value)
    with pytest.raises(KeyError, match="out of range"):
        get_task(10)


def test_suite_table_holds_official_settings():
    s = get_suite("libero_object")
    assert (s.max_steps, s.warmup_steps, s.control_hz, s.num_init_states) == (280, 10, 20, 50)
    assert s.warmup_action == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0)
    assert set(SUITES) == {"libero_object", "libero_object_pairs", "libero_10"}
    pairs = get_suite("libero_object_pairs")  # LIBERO-Object's files and settings, LIBERO-10's step limit
    assert pairs.max_steps == 520 and (pairs.bddl_folder, pairs.warmup_steps, pairs.num_init_states) == (
        s.bddl_folder, s.warmup_steps, s.num_init_states)
    ten = get_suite("libero_10")  # LIBERO-10's own files, its step limit (its two-object basket tasks)
    assert (ten.bddl_folder, ten.init_folder, ten.max_steps, ten.num_init_states) == ("libero_10", "libero_10", 520, 50)
    with pytest.raises(KeyError, match="valid suites"):
        get_suite("libero_99")
