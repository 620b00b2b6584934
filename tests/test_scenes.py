"""glovla.scenes and the simulator's scene-builder protocol: ids resolve to builders, a plain
simulator refuses ids, and a user-written scene plugs in without touching the simulator."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.scenes import resolve
from glovla.sim import LiberoSim, SimConfig
from glovla.sim.scene import BuiltScene, SceneBuilder, is_clean


def test_resolve_maps_ids_to_builders():
    assert resolve(None) is None and resolve(K.CLEAN_SCENE) is None
    b = resolve("clutter-3")
    assert isinstance(b, SceneBuilder) and b.id == "clutter-3"
    assert resolve(b) is b
    built = b.build(__import__("glovla.sim", fromlist=["get_task"]).get_task("ketchup"))
    assert isinstance(built, BuiltScene) and built.id == "clutter-3"
    assert built.bddl_name == "clutter-3__" + built.task.name + ".bddl"
    with pytest.raises(KeyError, match="valid scenes"):
        resolve("no-such-scene")


def test_is_clean():
    assert is_clean(None) and is_clean("clean")
    assert not is_clean("clutter-3") and not is_clean(resolve("clutter-3"))


def test_a_simulator_without_a_resolver_refuses_scene_ids_before_building():
    sim = LiberoSim(SimConfig(image_size=64))
    with pytest.raises(KeyError, match="resolves no scene ids"):
        sim.reset("ketchup", 0, scene="clutter-3")
    assert not sim.built


class _TintedFloor:
    """A user's scene: the clean task with a red floor (appearance only)."""

    id = "test-red-floor"

    def build(self, task):
        return _BuiltTintedFloor(task)


class _BuiltTintedFloor:
    id = "test-red-floor"

    def __init__(self, task):
        self.task = task
        self.rgba = None

    @property
    def bddl_name(self):
        return f"{self.id}__{self.task.name}.bddl"

    def bddl(self, source):
        return source

    def bind(self, inner_env):
        raw = inner_env.sim.model._model
        self.mat = raw.material("floorplane").id
        self.rgba = raw.mat_rgba[self.mat].copy()

    def reset(self, sim, state):
        raw = sim.raw_env.env.sim.model._model
        raw.mat_rgba[self.mat] = [1.0, 0.0, 0.0, 1.0]
        raw.mat_texid[self.mat] = -1
        sim.raw_env.set_init_state(state)


@pytest.mark.sim
def test_a_user_scene_plugs_in_through_the_protocol(sim):
    obs_clean = sim.reset("ketchup", 0)
    img_clean = sim.observe(pixels=True)[K.IMAGE].astype(float)
    state_clean = sim.get_state()
    obs = sim.reset("ketchup", 0, scene=_TintedFloor())
    assert sim.scene.id == "test-red-floor"
    np.testing.assert_array_equal(sim.get_state(), state_clean)  # same layout, same init state
    np.testing.assert_array_equal(obs[K.STATE], obs_clean[K.STATE])
    img = sim.observe(pixels=True)[K.IMAGE].astype(float)
    red = img[..., 0] - img[..., 1]
    assert red.mean() > (img_clean[..., 0] - img_clean[..., 1]).mean() + 20  # the floor turned red
    sim.reset("ketchup", 0)  # and back
    assert sim.scene is None


def _scene_file(tmp_path, scene_id="my-clutter", **changes):
    import json

    spec = {"id": scene_id, "difficulty": "easy", "seed": 4242,
            "perturbations": [{"type": "clutter", "severity": 2}], "description": "a user's scene", **changes}
    path = tmp_path / f"{scene_id}.json"
    path.write_text(json.dumps(spec))
    return str(path)


def test_a_users_scene_file_resolves_validates_and_counts_as_a_challenge_scene(tmp_path):
    from glovla.challenge import SceneSpecError
    from glovla.scenes import spec_of, suite_of

    path = _scene_file(tmp_path)
    assert resolve(path).id == "my-clutter" and spec_of(path).seed == 4242
    assert suite_of(path) == "libero_challenge"
    with pytest.raises(SceneSpecError, match="shipped LIBERO-Challenge scene"):
        spec_of(_scene_file(tmp_path, "clutter-3"))
    with pytest.raises(SceneSpecError, match="severity"):
        spec_of(_scene_file(tmp_path, "bad", perturbations=[{"type": "clutter", "severity": 9}]))
    with pytest.raises(KeyError, match="does not exist"):
        resolve(str(tmp_path / "nope.json"))


def test_scene_files_join_the_scenes_argument(tmp_path):
    from glovla.cli.common import challenge_scenes

    path = _scene_file(tmp_path)
    assert challenge_scenes(["clean", path]) == [None, path]
    assert challenge_scenes([path, "clutter-1"]) == ["clutter-1", path]
    assert len(challenge_scenes(None)) == 50


@pytest.mark.sim
def test_rollout_in_a_users_scene_file(tmp_path, capsys):
    import json

    from glovla.cli import main

    path = _scene_file(tmp_path)
    assert main(["rollout", "--method", "glovla", "--policy", "oracle", "--task", "ketchup", "--scene", path,
                 "--image-size", "32", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["scene"] == path and rec["suite"] == "libero_challenge" and rec["success"] is True


def test_an_episode_names_its_task_s_suite_in_the_clean_scene_and_the_scene_s_elsewhere():
    from glovla.scenes import episode_suite

    assert episode_suite("ketchup", None) == episode_suite("ketchup", "clean") == "libero_object"
    assert episode_suite("ketchup+bbq_sauce", "clean") == "libero_object_pairs"  # the key a resumed eval finds
    assert episode_suite("ketchup", "clutter-3") == "libero_challenge"
    assert episode_suite("ketchup+bbq_sauce", "clutter-3") == "libero_challenge"


def test_validation_looks_resolve_by_number_and_name_their_suite():
    from glovla.cli.common import scenes_arg
    from glovla.errors import UnknownNameError
    from glovla.randomization import VALIDATION_SEED
    from glovla.scenes import resolve, suite_of

    b = resolve("look-3")
    assert b.id == "look-3" and suite_of("look-3") == "validation_looks"
    c = b.config
    assert (c.seed, c.p_floor, c.p_walls, c.light, c.camera_shift_m) == (VALIDATION_SEED + 3, 1.0, 1.0, (1.0, 1.0), 0.0)
    assert resolve("look-4").config.seed == VALIDATION_SEED + 4
    for bad in ("look-0", "look-x", "look-"):
        with pytest.raises(UnknownNameError, match="look-K"):
            resolve(bad)
    assert scenes_arg("validation_looks", None) == [f"look-{k}" for k in range(1, 6)]
    assert scenes_arg("validation_looks", ["look-9"]) == ["look-9"]
    with pytest.raises(ValueError, match="look-K"):
        scenes_arg("validation_looks", ["clutter-1"])
