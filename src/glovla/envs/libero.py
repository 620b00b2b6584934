"""``glovla/LiberoObject-v0``: one LIBERO-Object task as a Gymnasium environment.

Observation (a ``Dict`` space; units as :mod:`glovla.constants`):

- ``state`` (8,) float32: end-effector position (m), axis-angle (rad), finger positions (m); the
  vector entries' space is [-10, 10] (the workspace spans about a metre);
- ``object_center``, ``basket_center`` (3,) float32, m: c_o and c_b (exact in simulation, the
  centers GloVLA's transport controller uses);
- with ``pixels=True``, ``image`` and ``wrist_image`` (S, S, 3) uint8 (rotated 180 deg, openpi's
  LIBERO orientation).

Action: (7,) float32 in [-1, 1], LIBERO's OSC_POSE delta (position 0.05 m, rotation 0.5 rad per
unit; gripper -1 open, +1 close). Reward 1.0 on the step LIBERO's success predicate first holds,
else 0.0; ``terminated`` then; ``truncated`` at the suite's step limit (LIBERO-Object: 280).
``info``: ``success``, ``task``, ``scene``, ``init_index``, ``instruction``.
"""

from __future__ import annotations

import numpy as np

from glovla import constants as K
from glovla.extras import require

gym = require("gymnasium")
spaces = gym.spaces


class LiberoObjectEnv(gym.Env):
    """A LIBERO-Object task in the clean scene or a suite's scene.

    Args:
        task: task index or name (``glovla tasks``).
        scene: ``None``/``"clean"``, a LIBERO-Challenge id (``"hard-03"``) or a scene file.
        init_index: the official init state; ``None`` draws one from the ``reset`` seed.
        image_size: camera images, pixels (square).
        pixels: put both camera images in the observation (each costs a render per step).
        render_profile: :data:`glovla.sim.render.PROFILES` name.
        max_steps: step limit (default: the suite's).
        render_mode: ``"rgb_array"`` (``render()`` returns the agentview frame) or ``None``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, task="alphabet_soup", scene=None, init_index: int | None = None, image_size: int = 128,
                 pixels: bool = True, render_profile: str = "faithful", max_steps: int | None = None,
                 render_mode: str | None = "rgb_array"):
        from glovla.scenes import simulator
        from glovla.sim import SimConfig, get_task
        from glovla.sim.scene import is_clean

        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        self.task = get_task(task)
        self.scene = None if is_clean(scene) else scene
        if self.scene is not None:
            from glovla.scenes import spec_of

            spec_of(self.scene)  # an unknown id fails here, not at the first reset
        n = self.task.suite_spec.num_init_states
        if init_index is not None and not 0 <= int(init_index) < n:
            raise ValueError(f"init_index must be in [0, {n - 1}], got {init_index}")
        self.init_index = init_index
        self.pixels = bool(pixels)
        self.render_mode = render_mode
        self.max_steps = int(max_steps or self.task.suite_spec.max_steps)
        self._sim = simulator(SimConfig(image_size=int(image_size), render_profile=render_profile))
        size = int(image_size)
        # bounds: world positions within 10 m of the origin (the workspace is ~1 m), angles within pi
        vec = {k: spaces.Box(-10.0, 10.0, (d,), np.float32)
               for k, d in ((K.STATE, 8), (K.OBJECT_CENTER, 3), (K.BASKET_CENTER, 3))}
        if self.pixels:
            for k in K.PIXEL_KEYS:
                vec[k] = spaces.Box(0, 255, (size, size, 3), np.uint8)
        self.observation_space = spaces.Dict(vec)
        self.action_space = spaces.Box(-1.0, 1.0, (K.ACTION_DIM,), np.float32)
        self._current: int | None = None
        self._done = False

    def _obs(self) -> dict:
        raw = self._sim.observe(pixels=self.pixels)
        return {k: (raw[k] if k in K.PIXEL_KEYS else np.asarray(raw[k], np.float32)) for k in self.observation_space}

    def _info(self, success: bool) -> dict:
        return {"success": success, "task": self.task.short_name, "scene": self.scene,
                "init_index": self._current, "instruction": self.task.instruction}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        init = (options or {}).get("init_index", self.init_index)
        if init is None:
            init = int(self.np_random.integers(self.task.suite_spec.num_init_states))
        self._current = int(init)
        self._sim.reset(self.task, self._current, scene=self.scene)
        self._done = False
        return self._obs(), self._info(bool(self._sim.success()))

    def step(self, action):
        if self._current is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if not self.action_space.contains(a.astype(np.float32)):
            raise ValueError(f"action must be (7,) in [-1, 1], got {np.round(a, 3).tolist()}")
        self._sim.step(a)
        success = bool(self._sim.success())
        reward = 1.0 if success and not self._done else 0.0
        self._done = self._done or success
        truncated = self._sim.t >= self.max_steps and not success
        return self._obs(), reward, success, truncated, self._info(success)

    def render(self):
        if self.render_mode is None:
            return None
        if self._current is None:
            raise RuntimeError("call reset() before render()")
        return self._sim.render(self._sim.config.agentview_camera)

    def close(self):
        self._sim.close()
