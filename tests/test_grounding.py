"""Target identification: the privileged identifier reads the task; the language one reads the
instruction and says when it cannot decide."""

import pytest

from glovla.grounding import IDENTIFIERS, LanguageTarget, PrivilegedTarget, Target, category_of, get_identifier
from glovla.sim import get_task

OBJECTS = ["alphabet_soup_1", "cream_cheese_1", "tomato_sauce_1", "ketchup_1", "orange_juice_1", "milk_1",
           "butter_1", "basket_1"]
SOUP = get_task("alphabet_soup")


def test_privileged_ignores_the_instruction():
    t = PrivilegedTarget().identify("put the milk somewhere", SOUP, OBJECTS)
    assert (t.object_name, t.by, t.grasp_instruction) == ("alphabet_soup_1", "privileged", "pick up the alphabet soup")


@pytest.mark.parametrize("instruction, obj", [
    ("Kindly grab the alphabet soup and drop it into the basket", "alphabet_soup_1"),
    ("move the CREAM CHEESE box to the basket", "cream_cheese_1"),
    ("the soup goes in the basket", "alphabet_soup_1"),  # head noun, one object has it
    ("put the juice in the basket", "orange_juice_1"),
])
def test_language_finds_the_named_object(instruction, obj):
    t = LanguageTarget().identify(instruction, SOUP, OBJECTS)
    assert t.object_name == obj and t.reason == ""


@pytest.mark.parametrize("instruction, reason", [
    ("pick up the milk and the butter", "several objects"),
    ("put the sauce in the basket", "noun fits several"),  # tomato sauce and bbq sauce
    ("grasp the yellow dairy spread", "names none"),
    ("put it in the basket", "names none"),  # the basket is never the pick target
])
def test_language_says_when_it_cannot_decide(instruction, reason):
    objects = OBJECTS + ["bbq_sauce_1"]
    t = LanguageTarget().identify(instruction, SOUP, objects)
    assert t.object_name is None and reason in t.reason
    assert t.to_dict() == {"by": "language", "object": None, "reason": t.reason}
    with pytest.raises(ValueError, match="no target identified"):
        _ = t.grasp_instruction


def test_word_forms_and_categories():
    t = LanguageTarget().identify("barbecue sauce into the basket", SOUP, ["bbq_sauce_1", "basket_1"])
    assert t.object_name == "bbq_sauce_1"
    assert category_of("salad_dressing_12") == "salad_dressing"
    assert Target("milk_1", "x").grasp_instruction == "pick up the milk"


def test_registry_names_the_valid_identifiers():
    assert set(IDENTIFIERS) == {"privileged", "language"}
    with pytest.raises(KeyError, match="valid: \\['privileged', 'language'\\]"):
        get_identifier("vlm")
