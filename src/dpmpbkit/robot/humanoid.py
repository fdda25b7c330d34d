"""The simulated musculoskeletal humanoid: body states, low-level muscle control, sensors, pushes.

The API a controller or a collection loop needs::

    robot = Humanoid(params.robot, params.shoes, BodyState(5.0, 0.0, 0.0, "Hard-Bare"), seed=0)
    s = robot.reset()             # s = (z, f, l), 26 values
    s = robot.step(theta_ref)     # one 0.2 s control period
    robot.schedule_push(30.0, 0.2)  # applied during the next step(s)
    robot.fallen                  # True once the body tilts or sinks past the threshold

The low-level muscle controller stands in for Musashi's: the target ankle pitch
``theta_ref`` (the same for both legs, roll 0) becomes 12 target muscle lengths through
the model's own tendon-length-vs-angle map, evaluated at ``theta_ref + theta_offset``
(the calibration offset, so the real ankle angle differs from the command), shortened by
``target_tension / stiffness`` so that each muscle pulls the constant target tension of
100 N when the angle is reached.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..config import RobotParams, ShoeParams
from . import kept, mjcf
from .body_state import BodyState
from .health import diverged
from .layout import N_MUSCLES, N_ZMP
from .servo import CommandRamp

RAMP_CHUNK_STEPS = 10  # physics steps between updates of the muscle targets along a ramp
MUJOCO_WARNINGS: list[str] = []  # MuJoCo's own warning texts, newest last (kept out of the user's folder)


def _keep_warning(text: str) -> None:
    MUJOCO_WARNINGS.append(text.strip())
    del MUJOCO_WARNINGS[:-20]


# Without a handler MuJoCo writes MUJOCO_LOG.TXT into the current folder.
mujoco.set_mju_user_warning(_keep_warning)


class RobotFellError(RuntimeError):
    """The robot fell where a fall is not allowed (e.g. while settling in a body state)."""


class Humanoid:
    """One simulated robot in one body state. Deterministic for a given seed."""

    def __init__(
        self,
        robot: RobotParams,
        shoes: dict[str, ShoeParams],
        body_state: BodyState,
        seed: int,
    ):
        if body_state.shoe not in shoes:
            raise KeyError(f"shoe {body_state.shoe!r} is not defined; known shoes: {sorted(shoes)}")
        self.params = robot
        self.body_state = body_state
        self.shoe = shoes[body_state.shoe]
        self.seed = seed
        self.xml = mjcf.build_mjcf(  # the MJCF the model is compiled from (robot/export.py writes it out)
            timestep_s=robot.timestep_s,
            muscle_stiffness_n_per_m=robot.muscle_stiffness_n_per_m,
            muscle_damping_ns_per_m=robot.muscle_damping_ns_per_m,
            muscle_max_tension_n=robot.muscle_max_tension_n,
            muscle_moment_arm_m=robot.muscle_moment_arm_m,
            servo_stiffness_nm_per_rad=robot.servo_stiffness_nm_per_rad,
            servo_damping_nms_per_rad=robot.servo_damping_nms_per_rad,
        )
        self.model, self._length_map_angles, self._length_map = kept.compiled(self.xml)  # the shoe is written into it
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._chest_id = m.body("chest").id
        self._pelvis_id = m.body("pelvis").id
        self._torso_id = m.body("torso").id
        self._muscle_act = np.array([m.actuator(n).id for n in mjcf.MUSCLE_NAMES])
        self._muscle_tendon = np.array([m.tendon(n).id for n in mjcf.MUSCLE_NAMES])
        self._servo_act = {n: m.actuator(n).id for n in ("spine_pitch", "elbow_pitch_l", "elbow_pitch_r")}
        self._load_cell_site = np.array([m.site(n).id for n in mjcf.LOAD_CELL_NAMES])
        self._load_cell_adr = np.array([m.sensor(n).adr[0] for n in mjcf.LOAD_CELL_NAMES])
        self._pad_geoms = np.array(
            [m.geom(n.replace("load_cell_", "pad_")).id for n in mjcf.LOAD_CELL_NAMES]
        )
        self._qadr = {
            n: m.jnt_qposadr[m.joint(n).id]
            for n in ("ankle_pitch_l", "ankle_pitch_r", "ankle_roll_l", "ankle_roll_r", "spine_pitch",
                      "elbow_pitch_l", "elbow_pitch_r")
        }
        self._apply_shoe(self.shoe)
        self.physics_steps_per_control = robot.physics_steps_per_control
        self.rng = np.random.default_rng(seed)
        self.theta_ref = 0.0
        self.servo = CommandRamp(int(round(robot.command_ramp_s / robot.timestep_s)), RAMP_CHUNK_STEPS)
        self.time_steps = 0
        self._push_remaining = 0
        self._push_delay = 0
        self._push_force = np.zeros(3)
        self._push_body = self._chest_id
        self.push_steps_applied = 0
        self.diverged = False
        # ``frame_hook()`` is called every ``frame_every_steps`` physics steps when set (a
        # recorder of video frames); the physics is the same with or without it
        self.frame_hook = None
        self.frame_every_steps = 0
        self._steps_to_frame = 0

    def _mj_step(self, n: int) -> None:
        """n physics steps, stopping for ``frame_hook`` on its schedule."""
        if self.frame_hook is None or self.frame_every_steps <= 0:
            mujoco.mj_step(self.model, self.data, nstep=n)
            return
        while n > 0:
            if self._steps_to_frame <= 0:
                self.frame_hook()
                self._steps_to_frame = self.frame_every_steps
            k = min(n, self._steps_to_frame)
            mujoco.mj_step(self.model, self.data, nstep=k)
            self._steps_to_frame -= k
            n -= k

    # ------------------------------------------------------------------ body state

    def _apply_shoe(self, shoe: ShoeParams) -> None:
        for g in self._pad_geoms:
            self.model.geom_solref[g] = shoe.solref
            self.model.geom_solimp[g] = shoe.solimp
            self.model.geom_friction[g, 0] = shoe.friction
            # Without priority the friction of two geoms mixes by maximum; the sole decides.
            self.model.geom_priority[g] = 1

    def target_muscle_lengths(self, theta_ref: float) -> np.ndarray:
        """Low-level muscle controller: theta_ref (rad) -> 12 target muscle lengths (m)."""
        angle = theta_ref + math.radians(self.body_state.ankle_offset_deg)
        lengths = np.array(
            [np.interp(angle, self._length_map_angles, self._length_map[:, j]) for j in range(N_MUSCLES)]
        )
        return lengths - self.params.target_tension_n / self.params.muscle_stiffness_n_per_m

    def _set_controls(self, theta_ref: float) -> None:
        self.data.ctrl[self._muscle_act] = self.target_muscle_lengths(theta_ref)
        self.data.ctrl[self._servo_act["spine_pitch"]] = math.radians(self.body_state.spine_pitch_deg)
        elbow = math.radians(self.body_state.elbow_pitch_deg)
        self.data.ctrl[self._servo_act["elbow_pitch_l"]] = elbow
        self.data.ctrl[self._servo_act["elbow_pitch_r"]] = elbow

    # ------------------------------------------------------------------ reset and stepping

    def _standing_pose(self) -> None:
        """Put the body in its nominal standing pose, feet flat on the floor."""
        d, m = self.data, self.model
        mujoco.mj_resetData(m, d)
        lean = math.radians(self.body_state.ankle_offset_deg)
        d.qpos[3:7] = [math.cos(lean / 2), 0.0, math.sin(lean / 2), 0.0]  # pelvis pitched forward by `lean`
        for side in ("l", "r"):
            d.qpos[self._qadr[f"ankle_pitch_{side}"]] = lean
        d.qpos[self._qadr["spine_pitch"]] = math.radians(self.body_state.spine_pitch_deg)
        d.qpos[self._qadr["elbow_pitch_l"]] = math.radians(self.body_state.elbow_pitch_deg)
        d.qpos[self._qadr["elbow_pitch_r"]] = math.radians(self.body_state.elbow_pitch_deg)
        mujoco.mj_kinematics(m, d)
        pads = d.geom_xpos[self._pad_geoms]
        ankles = np.array([d.xpos[m.body(f"foot_{s}").id] for s in ("l", "r")])
        # Shift the base so the pads rest on the floor and the feet are centred at the origin.
        d.qpos[0] -= ankles[:, 0].mean()
        d.qpos[1] -= ankles[:, 1].mean()
        d.qpos[2] -= pads[:, 2].min() - mjcf.PAD_RADIUS + 1e-4
        mujoco.mj_forward(m, d)

    def reset(self) -> np.ndarray:
        """Stand the robot up in its body state, let it settle with theta_ref = 0, return s."""
        self.diverged = False
        self.theta_ref = 0.0
        self.servo.reset()
        self._push_remaining = 0
        self._push_delay = 0
        kept.settle((self.params, self.shoe, self.body_state), self.model, self.data, self._settle)  # all it depends on
        self._check_health()
        if self.fallen:
            raise RobotFellError(f"the robot falls while standing still in body state {self.body_state.name}")
        self.time_steps = 0
        return self.observe()

    def _settle(self) -> None:
        """The standing pose, then ``settle_s`` of physics at theta_ref = 0."""
        self._standing_pose()
        self.data.xfrc_applied[:] = 0.0
        self._set_controls(0.0)
        n = int(round(self.params.settle_s / self.params.timestep_s))
        if n:
            mujoco.mj_step(self.model, self.data, nstep=n)

    def step(self, theta_ref: float) -> np.ndarray:
        """Hold theta_ref (rad) for one control period; return the new state s."""
        if not math.isfinite(theta_ref):
            raise ValueError(f"theta_ref must be finite, got {theta_ref}")
        self.theta_ref = float(theta_ref)
        for target, k in self.servo.segments(self.theta_ref, self.physics_steps_per_control):
            self._set_controls(target)
            self.advance(k)
        self.time_steps += 1
        return self.observe()

    def advance(self, n: int) -> None:
        """Advance n physics steps with the current controls, applying a scheduled push."""
        while n > 0:
            if self._push_delay > 0:
                k = min(n, self._push_delay)
                self._mj_step(k)
                self._push_delay -= k
            elif self._push_remaining > 0:
                k = min(n, self._push_remaining)
                self.data.xfrc_applied[self._push_body, :3] = self._push_force
                self._mj_step(k)
                self._push_remaining -= k
                self.push_steps_applied += k
                if self._push_remaining == 0:
                    # xfrc_applied persists until overwritten: clear it the moment the push ends.
                    self.data.xfrc_applied[self._push_body, :] = 0.0
            else:
                k = n
                self._mj_step(k)
            n -= k
            self._check_health()

    def _check_health(self) -> None:
        """Mark the simulation diverged on any of MuJoCo's divergence warnings, a non-finite
        position, velocity or acceleration, or an absurd speed. Once diverged, it stays so
        until :meth:`reset`."""
        self.diverged = self.diverged or diverged(self.data)

    def schedule_push(
        self,
        force_n: float,
        duration_s: float,
        direction: tuple[float, float, float] = (1.0, 0.0, 0.0),
        delay_s: float = 0.0,
        link: str = "chest",
    ) -> int:
        """Push ``link`` (a body: chest, torso, pelvis, ...) with ``force_n`` along ``direction``
        for round(duration/dt) physics steps, at the link's centre of mass.

        The push starts ``delay_s`` after the current time, during the following
        :meth:`step` calls. Returns the number of physics steps it will act.
        """
        if duration_s <= 0 or delay_s < 0:
            raise ValueError("a push needs duration_s > 0 and delay_s >= 0")
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, link)
        if body < 0:
            names = [self.model.body(i).name for i in range(1, self.model.nbody)]
            raise ValueError(f"no link {link!r} to push; the robot's links are {names}")
        if self._push_remaining > 0:
            self.data.xfrc_applied[self._push_body, :] = 0.0
        self._push_body = body
        direction = np.asarray(direction, dtype=float)
        norm = np.linalg.norm(direction)
        if norm == 0:
            raise ValueError("push direction must be non-zero")
        dt = self.params.timestep_s
        self._push_force = force_n * direction / norm
        self._push_delay = int(round(delay_s / dt))
        self._push_remaining = int(round(duration_s / dt))
        self.push_steps_applied = 0
        return self._push_remaining

    # ------------------------------------------------------------------ sensors

    def load_cell_forces(self) -> np.ndarray:
        """The 12 load-cell readings (N), noise-free: left foot 0-5, right foot 6-11."""
        return self.data.sensordata[self._load_cell_adr].copy()

    def zmp_true(self) -> np.ndarray:
        """ZMP (m) from the 12 load cells, noise-free, in the frame of the feet's initial position."""
        forces = self.load_cell_forces()
        total = forces.sum()
        if total <= 1e-9:
            return np.full(2, np.nan)
        xy = self.data.site_xpos[self._load_cell_site, :2]
        return forces @ xy / total

    def support_points_xy(self) -> np.ndarray:
        """(12, 2): the load cells' world x-y; their hull is the support polygon."""
        return self.data.site_xpos[self._load_cell_site, :2]

    def muscle_tension(self) -> np.ndarray:
        """f: the 12 muscle tensions (N), >= 0 (pull only), noise-free."""
        return -self.data.actuator_force[self._muscle_act]

    def muscle_length(self) -> np.ndarray:
        """l: the 12 muscle lengths (m), noise-free."""
        return self.data.ten_length[self._muscle_tendon].copy()

    def ankle_pitch(self) -> float:
        """Mean real ankle pitch of both legs (rad)."""
        q = self.data.qpos
        return 0.5 * (q[self._qadr["ankle_pitch_l"]] + q[self._qadr["ankle_pitch_r"]])

    def sensor_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """What s = (z, f, l) can read, (low, high): the ZMP within the sole pads' reach plus 6 cm
        (the feet may slide after a push); tensions in [0, the muscles' maximum] (pull-only
        actuators, force-limited); lengths within the robot's muscle-length map over the ankle's
        pitch range, widened by 3 cm for roll; each widened by 5 standard deviations of its
        sensor noise."""
        noise = self.params.noise
        reach = max(max(abs(x) for x in mjcf.PAD_X), mjcf.FOOT_HALF_WIDTH_Y + max(abs(y) for y in mjcf.PAD_Y))
        z = np.full(N_ZMP, reach + 0.06 + 5 * noise.zmp_m)
        lengths = self._length_map
        low = np.concatenate([-z, np.full(N_MUSCLES, -5 * noise.tension_n),
                              lengths.min(axis=0) - 0.03 - 5 * noise.length_m])
        high = np.concatenate([z, np.full(N_MUSCLES, self.params.muscle_max_tension_n + 5 * noise.tension_n),
                               lengths.max(axis=0) + 0.03 + 5 * noise.length_m])
        return low, high

    def observe(self) -> np.ndarray:
        """s = (z, f, l): ZMP (m), muscle tensions (N), muscle lengths (m), with seeded sensor noise."""
        noise = self.params.noise
        z = self.zmp_true() + noise.zmp_m * self.rng.standard_normal(N_ZMP)
        f = self.muscle_tension() + noise.tension_n * self.rng.standard_normal(N_MUSCLES)
        l = self.muscle_length() + noise.length_m * self.rng.standard_normal(N_MUSCLES)
        return np.concatenate([z, f, l])

    @property
    def fallen(self) -> bool:
        """True if the torso tilts past fall_tilt_deg, the pelvis sinks below fall_height_m,
        both feet have left the floor (no load on any load cell), or the simulation diverged."""
        d = self.data
        up = d.xmat[self._torso_id].reshape(3, 3)[:, 2]
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, up[2]))))
        airborne = self.load_cell_forces().sum() <= 1e-6
        if self.diverged:  # a simulation blown up (by wild commands or forces) counts as a fall
            return True
        return (not np.isfinite(d.qpos).all() or tilt > self.params.fall_tilt_deg or d.xpos[self._pelvis_id, 2] < self.params.fall_height_m
                or airborne)
