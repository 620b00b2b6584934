"""Target identification: which object the instruction asks GloVLA to move (Sec. III-A).

GloVLA "identifies the target object referenced by the instruction" and derives its phase
instructions from it: ell_g = "pick up the <object>", ell_p = "place it in the basket". The step
is a swappable component with one method::

    identify(instruction, task, objects) -> Target

- ``privileged`` (the default, as the paper does in simulation): the object of the task's BDDL
  goal, whatever the instruction says;
- ``language``: the instruction alone, matched against the categories of the objects in the
  scene (an object ``butter_1`` has category ``butter``): a category whose words appear in the
  instruction as a phrase wins; failing that, a category whose last word (its head noun:
  ``soup``, ``cheese``, ``dressing``) appears, if only one object has it. No match, or several,
  and it says so: the :class:`Target` has ``object_name = None`` and a ``reason``, and GloVLA
  does not move (the episode fails as "target: not identified").

The basket is the place target, never a pick target. FullVLA needs none of this: it gets the
instruction itself.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from glovla.errors import UnknownNameError

#: Object categories that are never what is picked up (the place target).
CONTAINERS = ("basket",)
#: Spellings of a category word that mean the same (the instruction side).
WORD_FORMS = MappingProxyType({"barbecue": "bbq"})


@dataclass(frozen=True)
class Target:
    """What target identification decided.

    Attributes:
        object_name: the MuJoCo object name (``butter_1``), or ``None`` when none was identified.
        by: the identifier's name (``privileged`` / ``language``).
        reason: why none was identified (``""`` when one was).
    """

    object_name: str | None
    by: str
    reason: str = ""

    @property
    def category(self) -> str | None:
        return None if self.object_name is None else category_of(self.object_name)

    @property
    def grasp_instruction(self) -> str:
        """ell_g for this target (Sec. III-A)."""
        if self.object_name is None:
            raise ValueError(f"no target identified ({self.reason})")
        return f"pick up the {self.category.replace('_', ' ')}"

    def to_dict(self) -> dict:
        return {"by": self.by, "object": self.object_name, **({"reason": self.reason} if self.reason else {})}


def category_of(object_name: str) -> str:
    """``alphabet_soup_1`` -> ``alphabet_soup`` (LIBERO numbers object instances)."""
    return re.sub(r"_\d+$", "", object_name)


def _words(text: str) -> list[str]:
    words = re.findall(r"[a-z]+", text.lower())
    return [WORD_FORMS.get(w, w) for w in words]


def _has_phrase(words: list[str], phrase: list[str]) -> bool:
    n = len(phrase)
    return any(words[i:i + n] == phrase for i in range(len(words) - n + 1))


class PrivilegedTarget:
    """The BDDL goal's object (the task's target), whatever the instruction says."""

    name = "privileged"

    def identify(self, instruction: str, task, objects: Iterable[str]) -> Target:
        return Target(task.object_name, self.name)


class LanguageTarget:
    """The scene object the instruction names (see the module docstring for the rule)."""

    name = "language"

    def identify(self, instruction: str, task, objects: Iterable[str]) -> Target:
        words = _words(instruction)
        candidates = {o: category_of(o).split("_") for o in objects if category_of(o) not in CONTAINERS}
        full = [o for o, phrase in candidates.items() if _has_phrase(words, phrase)]
        if len(full) == 1:
            return Target(full[0], self.name)
        if len(full) > 1:
            return Target(None, self.name, f"the instruction names several objects: {sorted(map(category_of, full))}")
        heads: dict[str, list[str]] = {}
        for o, phrase in candidates.items():
            heads.setdefault(phrase[-1], []).append(o)
        hit = [objs for head, objs in heads.items() if head in words]
        if len(hit) == 1 and len(hit[0]) == 1:
            return Target(hit[0][0], self.name)
        if hit:
            return Target(None, self.name, f"the instruction's noun fits several objects: "
                          f"{sorted(category_of(o) for objs in hit for o in objs)}")
        return Target(None, self.name, "the instruction names none of the scene's objects")


#: Identifier name -> class. A new identifier (e.g. a VLM that reads the instruction) is one entry.
IDENTIFIERS: Mapping[str, type] = MappingProxyType({
    PrivilegedTarget.name: PrivilegedTarget,
    LanguageTarget.name: LanguageTarget,
})
#: The identifier of the paper's simulated numbers.
DEFAULT_IDENTIFIER = PrivilegedTarget.name


def get_identifier(name: str):
    """An identifier by name; an unknown one lists the valid names."""
    if name not in IDENTIFIERS:
        raise UnknownNameError(f"unknown target identifier {name!r}; valid: {list(IDENTIFIERS)}")
    return IDENTIFIERS[name]()
