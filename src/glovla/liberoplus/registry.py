"""The LIBERO-Plus object suite's variants, selected by axis, task or name.

::

    select(["camera"])                     # the 396 camera variants
    select(["exact"])                      # every variant reproduced exactly (1765)
    select(["noise", "butter"])            # noise variants of the butter task
    select(["pick_up_the_milk_and_place_it_in_the_basket_light_3"])

Keys of one kind are a union; kinds combine as an intersection (axes x tasks x names).
"""

from __future__ import annotations

from glovla.errors import UnknownNameError
from glovla.liberoplus.variants import AXES, Variant, parse_variant
from glovla.sim.tasks import get_task, task_names

#: The suite name in ``glovla eval --suite`` and in records.
SUITE_NAME = "libero_plus_object"
#: Group keys beyond the axis names.
GROUPS = ("all", "exact", "approximate")


def all_variants(data=None) -> tuple[Variant, ...]:
    """Every object-suite variant, in LIBERO-Plus's order."""
    if data is None:
        from glovla.liberoplus.data import default_data

        data = default_data()
    return tuple(parse_variant(n) for n in data.variant_names("libero_object"))


def select(keys, data=None) -> list[Variant]:
    """Variants named by axes / groups, tasks (short or full names) and variant names.

    ``None`` or an empty list selects all 2518. An unknown key raises ``KeyError`` listing the
    valid kinds of key.
    """
    variants = all_variants(data)
    if not keys:
        return list(variants)
    by_name = {v.name: v for v in variants}
    axes, tasks, names = set(), set(), set()
    for k in keys:
        if k in AXES or k in GROUPS:
            axes.add(k)
        elif k in by_name:
            names.add(k)
        else:
            try:
                tasks.add(get_task(k).name)
            except KeyError:
                raise UnknownNameError(
                    f"unknown LIBERO-Plus key {k!r}: give axes {list(AXES)}, groups {list(GROUPS)}, tasks "
                    f"{task_names()} or variant names (`glovla plus list`)") from None

    def on_axis(v: Variant) -> bool:
        return ("all" in axes or v.axis in axes or ("exact" in axes and v.exact)
                or ("approximate" in axes and not v.exact))

    out = [v for v in variants
           if (not axes or on_axis(v)) and (not tasks or v.base in tasks) and (not names or v.name in names)]
    return out
