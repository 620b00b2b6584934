"""What several subcommands share: the run flags (:class:`RunConfig`), tasks, scenes, image sizes."""

from __future__ import annotations

import argparse
from collections.abc import Mapping

from glovla.cli.flags import add_config_flags, config_from_args
from glovla.evaluation.protocol import RunConfig

#: exit status of a long job (eval) that ran but recorded errors for some episodes (usage errors: 2)
EXIT_EPISODE_ERRORS = 3

#: --help of the run flags where a command's meaning is narrower than :class:`RunConfig`'s
TASKS_HELP = "LIBERO-Object tasks, names or indices (default: all 10)"


def add_run_flags(parser: argparse.ArgumentParser, *, defaults: Mapping | None = None,
                  help: Mapping[str, str] | None = None, only=("tasks", "episodes", "workers", "seed", "out"),
                  required=()) -> None:
    """The :class:`RunConfig` flags (``--tasks --episodes --workers --seed --out``) with this
    command's defaults and help."""
    add_config_flags(parser, RunConfig, only=only, defaults=defaults, help={"tasks": TASKS_HELP, **(help or {})},
                     required=required)


def run_config(args: argparse.Namespace) -> RunConfig:
    return config_from_args(RunConfig, args)


def tasks_arg(values) -> list:
    """Task specs for ``--tasks`` values (names, indices, comma lists; none given: all ten)."""
    return RunConfig(tasks=tuple(values or ())).task_list()


def challenge_scenes(values) -> list:
    """``--scenes`` for challenge commands: ids, difficulties, types, 'clean' (None) or scene files."""
    from glovla.challenge import CLEAN, select
    from glovla.scenes import is_scene_file, spec_of

    files = [v for v in (values or []) if is_scene_file(v)]
    for f in files:
        spec_of(f)  # validated now, before any work
    keys = [v for v in (values or []) if v != CLEAN and v not in files]
    out = [None] if values and CLEAN in values else []
    if keys or not values:  # nothing but 'clean' and files given: no shipped scenes
        out += [s.id for s in select(keys)]
    return out + files


#: ``--suite`` values of ``glovla eval``.
EVAL_SUITES = ("libero_object", "libero_challenge", "libero_plus_object", "validation_looks")
#: the looks ``--suite validation_looks`` evaluates when ``--scenes`` is not given
DEFAULT_LOOKS = 5


def scenes_arg(suite: str, values) -> list:
    """Scenes to evaluate: ``[None]`` (clean) for libero_object; ids for libero_challenge;
    variant names for libero_plus_object (``--scenes``: axes, groups, tasks or names); ``look-K``
    ids for validation_looks (default ``look-1`` .. ``look-5``)."""
    if suite not in EVAL_SUITES:
        raise ValueError(f"unknown --suite {suite!r}; valid: {list(EVAL_SUITES)}")
    if suite == "libero_object":
        if values:
            raise ValueError("--scenes needs --suite libero_challenge, libero_plus_object or validation_looks")
        return [None]
    if suite == "libero_plus_object":
        from glovla.liberoplus import select

        return [v.name for v in select(values)]
    if suite == "validation_looks":
        from glovla.randomization import look_index

        ids = list(values) if values else [f"look-{k}" for k in range(1, DEFAULT_LOOKS + 1)]
        for v in ids:
            try:
                look_index(v)
            except KeyError as e:
                raise ValueError(f"--scenes {v!r}: {e.args[0]}") from None
        return ids
    return challenge_scenes(values)


def check_scene(scene: str | None) -> None:
    """An unknown id or a bad scene file fails here, before a simulator starts."""
    if scene is not None:
        from glovla.scenes import resolve

        resolve(scene)
