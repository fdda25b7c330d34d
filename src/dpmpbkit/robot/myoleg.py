"""MyoLeg (MyoSuite's musculoskeletal legs, ``myo-sim``) as a plant of the study (E11).

The installed package's model (``myo_sim.load_spec``) is edited in code, never copied:
the floor moves to the pedestal's top (whose collisions go off), the floor contact gets
``myoleg.floor_solref``, hips, knees and toes are held at the stance by joint equalities,
and a torso load becomes a child body of explicit mass. The 22 ankle-crossing muscles
(11 per side) stand the body under a muscle-length controller, the analogue of Musashi's
low level: ``a = clip(a0 + k_p (l - l_target(theta_ref)) + k_d dl/dt + noise, 0, 1)``
every ``muscle_control_period_s``, with ``l_target`` the muscles' lengths at the stance
whose ankle angle is ``stance.ankle_rad + theta_ref + theta_offset`` (the calibration
offset). MyoLeg's axes: forward -y, left +x, up z.

s = (z, f, l): the centre of pressure z (forward, lateral; m) from the foot-floor contact
forces, relative to the ankles' midpoint when stood up; the tensions f (N) and lengths l
(m) of ``state_muscles`` on the left, then the right leg.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from ..config import MyoLegParams
from . import kept
from .body_state import BodyState
from .health import diverged
from .myoleg_model import (CAMERA_LOOKAT_M, FOOT_BODIES, FORWARD_LEFT_UP, LENGTH_TABLE_RAD, LINKS, ROBOT_NAME, SIDES,  # noqa: F401
                           SUPPORT_AHEAD_M, check_body_state, compiled, state_labels)

class MyoLeg:
    """MyoLeg in one body state: ``spine_pitch_deg`` is the torso lean (hip flexion),
    ``ankle_offset_deg`` the calibration offset; ``load_kg`` at ``load_forward_m`` ahead
    of the torso and ``plantarflexor_scale`` (of every plantarflexor's force) are further
    body changes. Deterministic for a given seed."""

    def __init__(self, myoleg: MyoLegParams, body_state: BodyState, seed: int, load_kg: float = 0.0,
                 load_forward_m: float = 0.0, plantarflexor_scale: float = 1.0):
        check_body_state(myoleg, body_state)
        if not 0 < plantarflexor_scale <= 1 or load_kg < 0:
            raise ValueError("plantarflexor_scale must be in (0, 1] and load_kg >= 0")
        self.params, self.body_state, self.seed = myoleg, body_state, seed
        self.model = model = copy.copy(compiled(myoleg, body_state.spine_pitch_deg, load_kg, load_forward_m))
        self.data = mujoco.MjData(model)
        act = lambda names: np.array([model.actuator(f"{m}_{s}").id for s in SIDES for m in names])
        self._muscles = act(myoleg.ankle_muscles)
        self._state_muscles = act(myoleg.state_muscles)
        weak = act(myoleg.plantarflexors)
        model.actuator_gainprm[weak, 2] *= plantarflexor_scale  # F0, the muscle's peak isometric force
        model.actuator_biasprm[weak, 2] *= plantarflexor_scale
        self._qadr = {model.joint(i).name: model.jnt_qposadr[i] for i in range(model.njnt)}
        self._ankle_dofs = [model.jnt_dofadr[model.joint(f"{j}_{s}").id] for j in ("ankle_angle", "subtalar_angle")
                            for s in SIDES]
        self._floor = model.geom("floor").id
        self._torso = model.body("torso").id
        self._pelvis = model.body("pelvis").id
        self._feet = np.array([model.body(b).id for b in FOOT_BODIES])
        self._foot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in self._feet
                            and model.geom_contype[g]]
        self._length_table = self._tabulate_lengths()
        self.rng = np.random.default_rng(seed)
        self._noise_on = True
        self._body_change = (load_kg, load_forward_m, plantarflexor_scale)
        self.physics_steps_per_control = int(round(myoleg.control_period_s / myoleg.timestep_s))
        self._steps_per_update = int(round(myoleg.muscle_control_period_s / myoleg.timestep_s))
        self.theta_ref = 0.0
        self.diverged = False
        self.frame_hook = None
        self.frame_every_steps = 0
        self._steps_to_frame = 0
        self._push = None  # [delay steps, remaining steps, body, force]
        self.push_steps_applied = 0
        self._origin = np.zeros(3)
        self._up0 = np.array([0.0, 0.0, 1.0])

    # ------------------------------------------------------------------ the muscle-length controller

    def _stance_pose(self, ankle_rad: float) -> None:
        d = self.data
        mujoco.mj_resetData(self.model, d)
        p = self.params.stance
        stance = {"hip_flexion": p.hip_rad + math.radians(self.body_state.spine_pitch_deg), "knee_angle": p.knee_rad}
        for side in SIDES:
            for joint in self.params.held_joints:
                d.qpos[self._qadr[f"{joint}_{side}"]] = stance.get(joint, 0.0)
            d.qpos[self._qadr[f"ankle_angle_{side}"]] = ankle_rad

    def _tabulate_lengths(self) -> np.ndarray:
        rows = []
        for angle in LENGTH_TABLE_RAD:
            self._stance_pose(angle)
            mujoco.mj_fwdPosition(self.model, self.data)
            rows.append(self.data.actuator_length[self._muscles].copy())
        return np.array(rows)

    def target_muscle_lengths(self, theta_ref: float) -> np.ndarray:
        """l_target (m) of the ankle muscles for the command theta_ref (rad)."""
        angle = self.params.stance.ankle_rad + theta_ref + math.radians(self.body_state.ankle_offset_deg)
        x, table = LENGTH_TABLE_RAD, self._length_table
        if angle <= x[0]:
            return table[0].copy()
        if angle >= x[-1]:
            return table[-1].copy()
        j = int(np.searchsorted(x, angle, side="right")) - 1  # x[j] <= angle < x[j + 1]
        if angle == x[j]:
            return table[j].copy()
        # np.interp's own arithmetic, for all muscles at once (the same numbers, one lookup)
        slope = (table[j + 1] - table[j]) / (x[j + 1] - x[j])
        return slope * (angle - x[j]) + table[j]

    def _set_excitation(self, targets: np.ndarray) -> None:
        p, d = self.params, self.data
        a = (p.baseline_activation + p.length_gain_per_m * (d.actuator_length[self._muscles] - targets)
             + p.velocity_gain_s_per_m * d.actuator_velocity[self._muscles])
        if p.excitation_noise and self._noise_on:
            a = a + p.excitation_noise * self.rng.standard_normal(a.size)
        d.ctrl[:] = 0.0
        d.ctrl[self._muscles] = np.clip(a, 0.0, 1.0)

    # ------------------------------------------------------------------ reset and stepping

    def _feet_flat(self) -> None:
        """Pitch the whole body about the lateral axis so the feet lie as at the zero pose,
        then put them on the floor with the ankles' midpoint at the origin."""
        m, d = self.model, self.data
        calcn = m.body("calcn_r").id

        def foot_pitch(phi: float) -> float:
            d.qpos[3:7] = [math.cos(phi / 2), math.sin(phi / 2), 0.0, 0.0]
            mujoco.mj_kinematics(m, d)
            r = d.xmat[calcn].reshape(3, 3)
            return math.atan2(r[2, 1], r[1, 1])

        qpos = d.qpos.copy()
        d.qpos[7:] = 0.0
        flat = foot_pitch(0.0)
        d.qpos[:] = qpos
        low, high = -0.6, 0.6
        for _ in range(50):  # bisection: the foot's pitch is monotone in the body's
            mid = 0.5 * (low + high)
            if (foot_pitch(low) - flat) * (foot_pitch(mid) - flat) <= 0:
                high = mid
            else:
                low = mid
        foot_pitch(0.5 * (low + high))
        lowest = min(d.geom_xpos[g][2] - m.geom_rbound[g] if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_SPHERE
                     else d.geom_xpos[g][2] - m.geom_size[g][0] for g in self._foot_geoms)
        ankles = np.mean([d.xpos[m.body(f"talus_{s}").id] for s in SIDES], axis=0)
        d.qpos[0] -= ankles[0]
        d.qpos[1] -= ankles[1]
        d.qpos[2] -= lowest - m.geom_pos[self._floor][2] - 1e-3
        mujoco.mj_forward(m, d)

    def _updates(self, seconds: float) -> int:
        return int(round(seconds / self.params.muscle_control_period_s))

    def reset(self) -> np.ndarray:
        """Stand MyoLeg up in its body state (``myoleg.settle``) at theta_ref = 0; return s."""
        from .humanoid import RobotFellError

        self.diverged, self.theta_ref, self._push = False, 0.0, None
        kept.settle(("myoleg", self.params, self.body_state, self._body_change), self.model, self.data, self._settle)
        m, d = self.model, self.data
        self._check_health()
        self._up0 = d.xmat[self._torso].reshape(3, 3).T @ np.array([0.0, 0.0, 1.0])  # torso's up, its own frame
        self._origin = np.mean([d.xpos[m.body(f"talus_{s}").id] for s in SIDES], axis=0)
        if self.fallen:
            raise RobotFellError(f"MyoLeg falls while standing still in body state {self.body_state.name}")
        return self.observe()

    def _settle(self) -> None:
        """The settle of :meth:`reset`, without excitation noise (the same for every seed,
        so it is kept per process)."""
        p, m, d = self.params, self.model, self.data
        noise, self._noise_on = self._noise_on, False
        hook, self.frame_hook = self.frame_hook, None  # a camera films from the standing start, as on ours
        self._stance_pose(p.stance.ankle_rad + math.radians(self.body_state.ankle_offset_deg))
        self._feet_flat()
        root = d.qpos[:7].copy()
        targets = self.target_muscle_lengths(0.0)
        for _ in range(self._updates(p.settle.hold_s)):  # pelvis held: the muscles activate
            self._set_excitation(targets)
            mujoco.mj_step(m, d, nstep=self._steps_per_update)
            d.qpos[:7], d.qvel[:6] = root, 0.0
        damping = m.dof_damping[self._ankle_dofs].copy()
        m.dof_damping[self._ankle_dofs] = p.settle.ankle_damping_nms_per_rad
        self._run(targets, self._updates(p.settle.damped_s) * self._steps_per_update)
        m.dof_damping[self._ankle_dofs] = damping
        self._run(targets, self._updates(p.settle.free_s) * self._steps_per_update)
        self._noise_on, self.frame_hook = noise, hook

    def _run(self, targets: np.ndarray, n: int) -> None:
        """n physics steps, the excitations updated every muscle-control period, a scheduled
        push applied, the frame hook called on its schedule."""
        d = self.data
        while n > 0:
            k = min(n, self._steps_per_update)
            self._set_excitation(targets)
            if self._push is None and (self.frame_hook is None or self.frame_every_steps <= 0):
                mujoco.mj_step(self.model, d, nstep=k)
                n -= k
                self._check_health()
                continue
            for _ in range(k):
                if self._push is not None:
                    delay, remaining, body, force = self._push
                    if delay > 0:
                        self._push[0] -= 1
                    elif remaining > 0:
                        d.xfrc_applied[body, :3] = force
                        self._push[1] -= 1
                        self.push_steps_applied += 1
                    else:
                        d.xfrc_applied[body, :] = 0.0
                        self._push = None
                if self.frame_hook is not None and self.frame_every_steps > 0:
                    if self._steps_to_frame <= 0:
                        self.frame_hook()
                        self._steps_to_frame = self.frame_every_steps
                    self._steps_to_frame -= 1
                mujoco.mj_step(self.model, d)
            n -= k
            self._check_health()

    def step(self, theta_ref: float) -> np.ndarray:
        """Hold theta_ref (rad) for one control period, the ankle target ramped to it over
        ``command_ramp_s``; return s."""
        if not math.isfinite(theta_ref):
            raise ValueError(f"theta_ref must be finite, got {theta_ref}")
        previous, self.theta_ref = self.theta_ref, float(theta_ref)
        updates = self.physics_steps_per_control // self._steps_per_update
        ramp = max(1, self._updates(self.params.command_ramp_s))
        for j in range(updates):
            theta = previous + (self.theta_ref - previous) * min(1.0, (j + 1) / ramp)
            self._run(self.target_muscle_lengths(theta), self._steps_per_update)
        return self.observe()

    def _check_health(self) -> None:
        """Diverged (robot/health.py) stays so until :meth:`reset`."""
        self.diverged = self.diverged or diverged(self.data)

    def schedule_push(self, force_n: float, duration_s: float, direction: tuple[float, float, float] = (1.0, 0.0, 0.0),
                      delay_s: float = 0.0, link: str = "torso") -> int:
        """Push ``link`` with ``force_n`` along ``direction`` (forward, left, up) for
        round(duration/dt) physics steps, starting ``delay_s`` from now. Returns the steps."""
        if duration_s <= 0 or delay_s < 0:
            raise ValueError("a push needs duration_s > 0 and delay_s >= 0")
        if link not in LINKS:
            raise ValueError(f"no link {link!r} to push; MyoLeg's links are {list(LINKS)}")
        direction = np.asarray(direction, dtype=float)
        norm = np.linalg.norm(direction)
        if norm == 0:
            raise ValueError("push direction must be non-zero")
        if self._push is not None:
            self.data.xfrc_applied[self._push[2], :] = 0.0
        dt = self.params.timestep_s
        steps = int(round(duration_s / dt))
        force = force_n * (FORWARD_LEFT_UP.T @ (direction / norm))
        self._push = [int(round(delay_s / dt)), steps, self.model.body(link).id, force]
        self.push_steps_applied = 0
        return steps

    # ------------------------------------------------------------------ sensors

    def _floor_contacts(self) -> tuple[float, np.ndarray, list[np.ndarray]]:
        """(total vertical foot-floor force (N), its moment sum (world), the contact points)."""
        m, d = self.model, self.data
        total, moment, force, points = 0.0, np.zeros(3), np.zeros(6), []
        for i in range(d.ncon):
            c = d.contact[i]
            if self._floor not in (c.geom1, c.geom2):
                continue
            mujoco.mj_contactForce(m, d, i, force)
            vertical = abs((c.frame.reshape(3, 3).T @ force[:3])[2])
            total += vertical
            moment += vertical * c.pos
            points.append(c.pos)
        return total, moment, points

    def centre_of_pressure(self) -> tuple[np.ndarray, float]:
        """z (forward, lateral; m) relative to the ankles' midpoint when stood up, and the
        total vertical foot-floor force (N); z is NaN when no foot touches the floor."""
        total, moment, _ = self._floor_contacts()
        if total <= 1e-9:
            return np.full(2, np.nan), 0.0
        xy = FORWARD_LEFT_UP[:2] @ (moment / total - self._origin)
        return xy, total

    def zmp_true(self) -> np.ndarray:
        """The centre of pressure now, noise-free, world x-y (m); NaN with no foot on the floor."""
        total, moment, _ = self._floor_contacts()
        return moment[:2] / total if total > 1e-9 else np.full(2, np.nan)

    def support_points_xy(self) -> np.ndarray:
        """(K, 2): the foot-floor contact points' world x-y; their hull is the support polygon."""
        _, _, points = self._floor_contacts()
        return np.array(points).reshape(-1, 3)[:, :2]

    def muscle_tension(self) -> np.ndarray:
        """f: the state muscles' tensions (N), >= 0."""
        return -self.data.actuator_force[self._state_muscles]

    def muscle_length(self) -> np.ndarray:
        """l: the state muscles' lengths (m)."""
        return self.data.actuator_length[self._state_muscles].copy()

    def sensor_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """What s = (z, f, l) can read, (low, high): the centre of pressure within +-(the foot's
        reach ahead of the ankle + 6 cm), tensions in [0, twice the largest peak isometric force]
        (a muscle lengthened fast pulls up to 1.4 x F0, plus its passive force), lengths within
        the length table over the ankle's +-0.5 rad, widened by 3 cm for the subtalar joint;
        each widened by 5 standard deviations of its sensor noise."""
        noise, n = self.params.noise, self._state_muscles.size
        z = np.full(2, SUPPORT_AHEAD_M + 0.06 + 5 * noise.zmp_m)
        columns = [list(self._muscles).index(i) for i in self._state_muscles]
        lengths = self._length_table[:, columns]
        f_max = 2.0 * float(self.model.actuator_gainprm[self._state_muscles, 2].max())
        low = np.concatenate([-z, np.full(n, -5 * noise.tension_n), lengths.min(axis=0) - 0.03 - 5 * noise.length_m])
        high = np.concatenate([z, np.full(n, f_max + 5 * noise.tension_n), lengths.max(axis=0) + 0.03 + 5 * noise.length_m])
        return low, high

    def observe(self) -> np.ndarray:
        """s = (z, f, l) with seeded sensor noise."""
        noise = self.params.noise
        n = self._state_muscles.size
        z = self.centre_of_pressure()[0] + noise.zmp_m * self.rng.standard_normal(2)
        f = self.muscle_tension() + noise.tension_n * self.rng.standard_normal(n)
        l = self.muscle_length() + noise.length_m * self.rng.standard_normal(n)
        return np.concatenate([z, f, l])

    @property
    def fallen(self) -> bool:
        """True if the torso tilts past fall_tilt_deg from its standing orientation, the pelvis
        sinks below fall_height_m, no foot touches the floor, or the simulation diverged."""
        d = self.data
        if self.diverged or not np.isfinite(d.qpos).all():
            return True
        up = d.xmat[self._torso].reshape(3, 3) @ self._up0
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, up[2]))))
        return (tilt > self.params.fall_tilt_deg or d.xpos[self._pelvis, 2] < self.params.fall_height_m
                or self.centre_of_pressure()[1] <= 1e-6)

