"""Flags made from config dataclasses, and the commands' flags against their configs' defaults."""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import pytest

from glovla.cli import build_parser
from glovla.cli.flags import add_config_flags, config_from_args, field_docs, parse_overrides


@dataclass(frozen=True)
class Toy:
    """A config for the tests.

    Attributes:
        radius: sphere radius, m; a second line
            of help.
        name: what it is called.
    """

    radius: float = 0.2
    name: str = "ball"
    #: how many of them
    count: int = 3
    #: frames per second, or none
    fps: int | None = None
    loud: bool = False
    tags: tuple[str, ...] = ("a", "b")

    def __post_init__(self):
        if self.count < 1:
            raise ValueError(f"count must be >= 1, got {self.count}")


def _parser(**kw) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser()
    add_config_flags(p, Toy, **kw)
    return p


def test_help_comes_from_the_docstring_and_the_comments():
    docs = field_docs(Toy)
    assert docs["radius"] == "sphere radius, m; a second line of help."
    assert docs["count"] == "how many of them"
    assert docs["fps"] == "frames per second, or none"
    assert "loud" not in docs
    text = _parser().format_help()
    assert "sphere radius, m; a second line of help (default: 0.2)" in " ".join(text.split())


def test_types_and_defaults_round_trip_to_the_config():
    p = _parser()
    assert config_from_args(Toy, p.parse_args([])) == Toy()
    ns = p.parse_args(["--radius", "0.5", "--name", "cube", "--count", "7", "--fps", "12", "--loud",
                       "--tags", "x", "y", "z"])
    assert config_from_args(Toy, ns) == Toy(radius=0.5, name="cube", count=7, fps=12, loud=True, tags=("x", "y", "z"))
    assert config_from_args(Toy, p.parse_args(["--tags"])).tags == ("a", "b")  # an empty list keeps the default
    with pytest.raises(SystemExit):
        p.parse_args(["--count", "many"])


def test_command_defaults_required_choices_and_subsets():
    p = _parser(only=("count", "name"), defaults={"count": 9}, required=("name",), choices={"name": ["ball", "cube"]})
    assert [a.dest for a in p._actions if a.dest != "help"] == ["count", "name"]
    ns = p.parse_args(["--name", "cube"])
    assert config_from_args(Toy, ns, only=("count", "name")) == Toy(count=9, name="cube")
    with pytest.raises(SystemExit):
        p.parse_args([])  # --name is required
    with pytest.raises(SystemExit):
        p.parse_args(["--name", "cone"])
    with pytest.raises(ValueError, match="count must be >= 1"):  # the dataclass validates
        config_from_args(Toy, p.parse_args(["--name", "ball", "--count", "0"]), only=("count", "name"))
    with pytest.raises(AssertionError, match="no fields"):
        _parser(only=("colour",))


def test_overrides_are_typed_by_the_default_and_validated():
    assert parse_overrides(Toy, "--toy", ["radius=0.3", "count=2", "tags=1,2"]) == {
        "radius": 0.3, "count": 2, "tags": (1.0, 2.0)}
    with pytest.raises(ValueError, match="NAME one of"):
        parse_overrides(Toy, "--toy", ["colour=red"])
    with pytest.raises(ValueError, match="'x' is not a valid value for count"):
        parse_overrides(Toy, "--toy", ["count=x"])
    with pytest.raises(ValueError, match="count must be >= 1"):
        parse_overrides(Toy, "--toy", ["count=0"])
    assert parse_overrides(Toy, "--toy", ["name=cube"]) == {"name": "cube"}  # a string field stays a string
    from glovla.control.transport import TransportConfig

    assert parse_overrides(TransportConfig, "--transport", ["planner=clearance"]) == {"planner": "clearance"}
    with pytest.raises(ValueError, match="--transport: .*planner must be one of"):
        parse_overrides(TransportConfig, "--transport", ["planner=rrt"])
    assert parse_overrides(TransportConfig, "--transport", ["handoff=clearance"]) == {"handoff": "clearance"}
    with pytest.raises(ValueError, match="--transport: .*handoff must be one of"):
        parse_overrides(TransportConfig, "--transport", ["handoff=learned"])


# -- the commands' flags are their configs' fields ---------------------------------------------
def test_train_flags_default_to_the_train_config():
    from glovla.cli.train import TRAIN_FLAGS
    from glovla.policies.vla.config import TrainConfig, get_preset

    ns = build_parser().parse_args(["train", "--data", "d.hdf5", "--out", "o"])
    assert config_from_args(TrainConfig, ns, only=TRAIN_FLAGS, augment=get_preset(ns.augment)) == TrainConfig()
    ns = build_parser().parse_args(["train", "--data", "d.hdf5", "--out", "o", "--steps", "10", "--lr", "0.001",
                                    "--cameras", "wrist", "--image-norm", "instance"])
    cfg = config_from_args(TrainConfig, ns, only=TRAIN_FLAGS)
    assert (cfg.steps, cfg.lr, cfg.cameras, cfg.image_norm) == (10, 0.001, ("wrist",), "instance")
    with pytest.raises(SystemExit):
        build_parser().parse_args(["train", "--data", "d", "--out", "o", "--cameras", "overhead"])


def test_extract_and_demo_and_serve_flags_default_to_their_configs():
    from glovla.extraction.rules import ExtractionConfig
    from glovla.mainjob import MainJobConfig
    from glovla.policies.server import ServeConfig

    ns = build_parser().parse_args(["extract", "--demos", "a.hdf5", "--out", "o"])
    assert config_from_args(ExtractionConfig, ns, only=("r_o", "r_b")) == ExtractionConfig()
    from glovla.cli.common import run_config

    ns = build_parser().parse_args(["demo"])
    assert config_from_args(MainJobConfig, ns, exclude=("run",), run=run_config(ns)) == MainJobConfig()
    ns = build_parser().parse_args(["serve", "--policy", "zero"])
    assert config_from_args(ServeConfig, ns) == ServeConfig(policy="zero", host="127.0.0.1", port=8000)


def test_one_run_config_behind_eval_demo_feasibility_and_the_expert():
    from glovla.cli.common import run_config
    from glovla.evaluation.protocol import RunConfig

    p = build_parser()
    expect = {  # per command: (argv, the RunConfig it parses to)
        "eval": (["eval", "--method", "glovla", "--policy", "oracle", "--out", "o", "--tasks", "butter,milk"],
                 RunConfig(tasks=("butter,milk",), episodes=10, workers=1, seed=0, out="o")),
        "demo": (["demo", "--workers", "1"],
                 RunConfig(tasks=("alphabet_soup", "butter", "tomato_sauce"), episodes=1, workers=1, out="runs/demo")),
        "feasibility": (["challenge", "feasibility", "--episodes", "3"],
                        RunConfig(episodes=3, out="runs/feasibility")),
        "expert": (["expert", "eval", "--seed", "4"], RunConfig(episodes=50, seed=4)),
    }
    for name, (argv, want) in expect.items():
        assert run_config(p.parse_args(argv)) == want, name
    assert [t.short_name for t in expect["eval"][1].task_list()] == ["butter", "milk"]
    assert len(RunConfig().task_list()) == 10
    with pytest.raises(KeyError, match="unknown task 'mustard'"):
        RunConfig(tasks=("mustard",))
    with pytest.raises(ValueError, match="workers must be >= 1"):
        RunConfig(workers=0)
