"""robosuite's arm control on the physics substeps between two policy steps, without its overhead.

A LIBERO control step (20 Hz) is 25 MuJoCo substeps (2 ms each). Before every substep robosuite
runs its whole control stack in Python: the environment's ``_pre_action``, the robot's
``control``, the OSC controller's ``update`` and ``run_controller``, the gripper's action. On the
first substep of a step (the *policy step*) that stack also sets the controller's goal from the
action and fills the robot's history buffers; on the other 24 it only recomputes the torques for
the goal already set. Most of that time is Python bookkeeping around small numpy calls: names
looked up again on every call (``site_name2id``, ``actuator_name2id``), each Jacobian computed
twice (once for the velocity, once for the Jacobian itself), action and torque limits rebuilt
from the model on every access. In ``benchmarks/step_profile.py`` MuJoCo's own ``mj_step`` and
``mj_forward`` are under a third of a control step.

:class:`LeanArmControl` replaces only those 24 substeps' control. It reads the controller's goal,
gains and initial joints where robosuite keeps them, looks the ids up once, computes both
Jacobians in one ``mj_jacSite`` call, and performs robosuite's arithmetic with the same numpy and
MuJoCo calls, in the same order, on arrays of the same memory layout - the operational-space law
of robosuite 1.4's ``OSC`` controller (``osc.py``, ``run_controller``; the jitted
``control_utils.opspace_matrices`` and ``nullspace_torques`` are called as they are, and they
round differently for C- and Fortran-ordered inputs, so the layouts matter), torque clipping, the
Panda gripper's action. The policy step itself still runs through robosuite, so goals and the
robot's buffers stay robosuite's.

It also runs those substeps as MuJoCo's split step (:meth:`LeanArmControl.install`, ``split``):
``mj_step1`` / control / ``mj_step2`` instead of robosuite's ``mj_forward`` / control /
``mj_step``, which computes the forward dynamics twice per substep.

The torques, and every state after them, are bit-identical to robosuite's
(``tests/sim/test_env.py``); ``benchmarks/control_step.py`` measures the gain (2.0-2.3x per
control step against robosuite's, on a clean and a hard LIBERO-Challenge scene).

:func:`unsupported` says why an environment cannot take it (another controller, an interpolator,
variable impedance, several robots, a gripper other than the Panda's); then robosuite's path is
kept.
"""

from __future__ import annotations

import numpy as np

_CLOSE_DIRECTION = np.array([-1.0, 1.0])  # PandaGripper.format_action: the two fingers' senses


def _as_index(index):
    """``index`` (ints) as a slice where it is contiguous, else as an int array."""
    index = [int(i) for i in np.atleast_1d(index)]
    if index == list(range(index[0], index[0] + len(index))):
        return slice(index[0], index[0] + len(index))
    return np.asarray(index)


def unsupported(inner) -> str | None:
    """Why ``inner`` (a robosuite ``RobotEnv``) cannot take :class:`LeanArmControl`, or ``None``."""
    from robosuite.controllers.osc import OperationalSpaceController

    if len(getattr(inner, "robots", ())) != 1:
        return "not exactly one robot"
    robot = inner.robots[0]
    c = robot.controller
    if type(c) is not OperationalSpaceController:
        return f"controller {type(c).__name__} is not robosuite's OSC"
    if c.interpolator_pos is not None or c.interpolator_ori is not None:
        return "the controller interpolates its goal"
    if c.impedance_mode != "fixed":
        return f"impedance mode {c.impedance_mode!r} (the gains change with the action)"
    from robosuite.models.grippers.panda_gripper import PandaGripper

    if not robot.has_gripper or getattr(type(robot.gripper), "format_action", None) is not PandaGripper.format_action:
        return "not the Panda gripper's action"
    return None


class LeanArmControl:
    """The control of the non-policy substeps of one robosuite environment (see the module doc).

    :meth:`install` wraps ``inner._pre_action``: a policy substep goes to robosuite's own, every
    other substep to :meth:`substep`. With ``split`` it also wraps ``inner.step`` and the
    ``MjSim``'s ``forward`` and ``step`` so that a non-policy substep runs ``mj_step1``, the
    control, ``mj_step2`` in place of robosuite's ``mj_forward``, the control, ``mj_step``
    (:meth:`install`). Everything is read from the live controller at each call (robosuite makes
    a new controller on each reset), except ids and limits, which belong to the model and are read
    once (again if the environment ever builds a new ``MjSim``).
    """

    def __init__(self, inner):
        import mujoco
        from robosuite.utils.control_utils import nullspace_torques, opspace_matrices, orientation_error

        self._mujoco = mujoco
        self._opspace, self._nullspace, self._ori_error = opspace_matrices, nullspace_torques, orientation_error
        self._inner = inner
        self._bind()
        self.in_step = False  # inside the environment's step
        self.policy_done = False  # the step's first (policy) substep is over
        self.step1_done = False  # this substep's forward was mj_step1 (mj_step2 is owed)

    def _bind(self) -> None:
        """Ids, limits and raw MuJoCo structs of the environment's current ``MjSim``."""
        inner = self._inner
        self._sim = inner.sim
        robot = inner.robots[0]
        model = inner.sim.model
        self._m = model._model
        self._d = inner.sim.data._data
        self._nv = int(self._m.nv)
        self._site = int(model.site_name2id(robot.controller.eef_name))
        low, high = robot.torque_limits  # robot.py: actuator_ctrlrange of the arm's actuators
        self._torque_low, self._torque_high = np.array(low), np.array(high)
        grip = [model.actuator_name2id(a) for a in robot.gripper.actuators]
        ctrl_range = model.actuator_ctrlrange[grip]  # manipulator.py: grip_action's rescaling
        self._grip_bias = 0.5 * (ctrl_range[:, 1] + ctrl_range[:, 0])
        self._grip_weight = 0.5 * (ctrl_range[:, 1] - ctrl_range[:, 0])
        self._arm_ctrl = _as_index(robot._ref_joint_actuator_indexes)
        self._grip_ctrl = _as_index(grip)
        self._arm_dim = int(robot.controller.control_dim)
        self._action_dim = int(robot.action_dim)
        self._indexed = None  # the controller whose joint indices self._qpos / self._qvel are

    @classmethod
    def install(cls, inner, split: bool = True) -> LeanArmControl:
        """Route ``inner``'s non-policy substeps through a new instance; returns it.

        ``split``: also run those substeps as ``mj_step1`` / control / ``mj_step2``. robosuite's
        loop runs ``mj_forward`` before the control and then ``mj_step``, which computes the same
        forward dynamics again with the new controls; MuJoCo's split step computes the position-
        and velocity-dependent quantities the controller reads once (``mj_step1``) and the rest
        after the controls are set (``mj_step2``). Every ``mjData`` array stays bit-identical
        (Euler integrator; checked over 500 substeps of a scene with 128 contacts, and by
        ``tests/sim/test_env.py``). What differs is only what an observer inside the substep
        could see: acceleration-stage quantities (force sensors) are not recomputed with the old
        controls before the new ones are set; so leave ``split`` off when robosuite's
        observables, which read sensors after every substep, are on.
        """
        reason = unsupported(inner)
        if reason is not None:
            raise ValueError(f"lean control does not apply: {reason}")
        import mujoco

        if split and inner.sim.model._model.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER:
            split = False  # mj_step1 / mj_step2 cover the Euler and implicit integrators only; keep it simple
        lean = cls(inner)
        robosuite_pre_action = inner._pre_action

        def pre_action(action, policy_step=False):
            if policy_step:
                return robosuite_pre_action(action, policy_step)
            if inner.sim is not lean._sim:  # a new MjSim: new ids and arrays
                lean._bind()
            return lean.substep(action)

        inner._pre_action = pre_action
        if split:
            lean._install_split()
        return lean

    def _install_split(self) -> None:
        inner, sim, mujoco = self._inner, self._inner.sim, self._mujoco
        env_step, forward, sim_step = inner.step, sim.forward, sim.step

        def step(action):
            self.in_step, self.policy_done, self.step1_done = True, False, False
            try:
                return env_step(action)
            finally:
                self.in_step = self.policy_done = self.step1_done = False

        def split_forward():
            if self.in_step and self.policy_done and inner.sim is self._sim:
                mujoco.mj_step1(self._m, self._d)
                self.step1_done = True
            else:
                forward()

        def split_step(*args, **kwargs):
            if self.step1_done:
                self.step1_done = False
                mujoco.mj_step2(self._m, self._d)
            else:
                sim_step(*args, **kwargs)
            if self.in_step:
                self.policy_done = True

        inner.step, sim.forward, sim.step = step, split_forward, split_step

    def _index(self, c):
        """The controller's joint indices: for 1-D reads as slices where they are contiguous (the
        same elements as robosuite's index lists, with less work), and ``self._qvel_cols``, an
        int array, for the 2-D ones (the same layout as robosuite's lists give)."""
        if c is not self._indexed:
            self._qpos, self._qvel = _as_index(c.qpos_index), _as_index(c.qvel_index)
            self._qvel_cols = np.asarray(c.qvel_index, dtype=np.intp)
            self._indexed = c
        return self._qpos, self._qvel

    def substep(self, action) -> None:
        """Set the arm's torques and the gripper's control for one physics substep, as robosuite's
        ``RobotEnv._pre_action(action, policy_step=False)`` does."""
        if len(action) != self._action_dim:
            raise ValueError(f"environment got invalid action dimension -- expected {self._action_dim}, "
                             f"got {len(action)}")
        mujoco, d = self._mujoco, self._d
        robot = self._inner.robots[0]
        c = robot.controller
        qpos_index, qvel_index = self._index(c)
        if not self.step1_done:  # else mj_step1 has just computed what the controller reads
            c.sim.forward()  # what update() does first (a no-op right after the step's own forward)

        # Controller.update (as LIBERO's compatibility patch writes it for MuJoCo >= 3.4); copies
        # where robosuite copies, so that later reads see the same arrays
        nv, site = self._nv, self._site
        c.ee_pos = np.array(d.site_xpos[site])
        c.ee_ori_mat = np.array(d.site_xmat[site].reshape([3, 3]))
        jacp = np.zeros((3, nv))
        jacr = np.zeros((3, nv))
        mujoco.mj_jacSite(self._m, d, jacp, jacr, site)  # robosuite: each of the two twice
        qvel = d.qvel
        c.ee_pos_vel = np.dot(jacp, qvel)
        c.ee_ori_vel = np.dot(jacr, qvel)
        c.joint_pos = d.qpos[qpos_index].copy()
        c.joint_vel = qvel[qvel_index].copy()
        # the 2-D arrays as robosuite's advanced indexing lays them out (Fortran order): the
        # jitted operational-space functions below take another path, with other round-off,
        # for another layout
        cols = self._qvel_cols
        c.J_pos = np.array(jacp.reshape((3, -1))[:, cols])
        c.J_ori = np.array(jacr.reshape((3, -1))[:, cols])
        c.J_full = np.array(np.vstack([c.J_pos, c.J_ori]))
        mass_matrix = np.ndarray(shape=(nv, nv), dtype=np.float64, order="C")
        mujoco.mj_fullM(self._m, d, mass_matrix)
        c.mass_matrix = mass_matrix[cols, :][:, cols]

        # OperationalSpaceController.run_controller, fixed impedance, no interpolator
        ori_error = self._ori_error(np.array(c.goal_ori), c.ee_ori_mat)
        position_error = np.array(c.goal_pos) - c.ee_pos
        desired_force = np.multiply(position_error, c.kp[0:3]) + np.multiply(-c.ee_pos_vel, c.kd[0:3])
        desired_torque = np.multiply(ori_error, c.kp[3:6]) + np.multiply(-c.ee_ori_vel, c.kd[3:6])
        lambda_full, lambda_pos, lambda_ori, nullspace_matrix = self._opspace(
            c.mass_matrix, c.J_full, c.J_pos, c.J_ori)
        if c.uncoupling:
            decoupled_wrench = np.concatenate([np.dot(lambda_pos, desired_force),
                                               np.dot(lambda_ori, desired_torque)])
        else:
            decoupled_wrench = np.dot(lambda_full, np.concatenate([desired_force, desired_torque]))
        torques = np.dot(c.J_full.T, decoupled_wrench) + d.qfrc_bias[qvel_index]
        torques += self._nullspace(c.mass_matrix, nullspace_matrix, c.initial_joint, c.joint_pos, c.joint_vel)
        c.torques = torques
        c.new_update = True  # Controller.run_controller

        # SingleArm.control: clip (np.clip's elementwise min/max, without its wrapper), the
        # gripper (PandaGripper.format_action, Manipulator.grip_action), the arm's actuators
        robot.torques = np.minimum(np.maximum(torques, self._torque_low), self._torque_high)
        g = robot.gripper
        g.current_action = np.minimum(np.maximum(
            g.current_action + _CLOSE_DIRECTION * g.speed * np.sign(action[self._arm_dim:]), -1.0), 1.0)
        d.ctrl[self._grip_ctrl] = self._grip_bias + self._grip_weight * g.current_action
        d.ctrl[self._arm_ctrl] = robot.torques
