"""The robot as a Gymnasium environment: one step per control period, the paper's push.

An episode is one push trial as in :func:`dpmpbkit.loops.push_test`: the robot is stood
up in its body state, stands ``push.standing_steps`` control periods at theta_ref = 0 (the
mean ZMP there is z^ref), then is pushed (force, link, duration; at a seeded phase within
the first control period unless ``options["push_phase_s"]`` says otherwise) and the
agent chooses theta_ref every control period for ``push.steps`` steps.

* observation: s = (z, f, l), 26 values (ZMP m, 12 muscle tensions N, 12 muscle lengths m);
* action: theta_ref (rad), one value in the collection's bounds ``collect.theta_*_rad``;
* reward: -|z_x - z_x^ref| (m), so the return is -E_z of the paper's push tests while the
  robot stands; a fall ends the episode (``terminated``) and costs the ZMP bound for every
  step left, as E_z counts it;
* info: ``E_z`` so far (m), ``z_ref`` (m), ``fell``, ``body_state``, ``step``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..analysis.metrics import ZMP_BOUND_M
from ..config import Params, load_params
from ..robot import N_MUSCLES, N_ZMP, ZMP, BodyState, Humanoid, check_body_state


class BalanceEnv(gym.Env):
    """Push recovery of the simulated musculoskeletal humanoid (``dpmpbkit/Balance-v0``).

    ``reset(seed=..., options={...})`` options (all optional): ``spine_deg``,
    ``offset_deg``, ``elbow_deg``, ``shoe``, ``force_n``, ``link``, ``duration_s``,
    ``push_phase_s``. Without them the episode uses ``params.push`` at the body state
    given to the constructor.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, params: Params | str = "params.yaml", spine_deg: float = 0.0, offset_deg: float = 0.0,
                 elbow_deg: float = 0.0, shoe: str | None = None, render_mode: str | None = None):
        self.params = load_params(params) if isinstance(params, str) else params
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: only 'rgb_array' (or None)")
        self.render_mode = render_mode
        self.defaults = {"spine_deg": spine_deg, "offset_deg": offset_deg, "elbow_deg": elbow_deg,
                         "shoe": shoe or self.params.collect.shoe, "force_n": self.params.push.force_n,
                         "link": self.params.push.link, "duration_s": self.params.push.duration_s,
                         "push_phase_s": None}
        c = self.params.collect
        self.action_space = spaces.Box(np.float32(c.theta_min_rad), np.float32(c.theta_max_rad), shape=(1,),
                                       dtype=np.float32)
        # what the sensors can read: the ZMP within 1 m, tensions up to twice the muscles' maximum
        # (noise and impacts), lengths within 2 m; readings are clipped into it
        high_f = 2.0 * self.params.robot.muscle_max_tension_n
        low = np.concatenate([np.full(N_ZMP, -1.0), np.full(N_MUSCLES, -high_f), np.zeros(N_MUSCLES)])
        high = np.concatenate([np.full(N_ZMP, 1.0), np.full(N_MUSCLES, high_f), np.full(N_MUSCLES, 2.0)])
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.metadata = dict(self.metadata, render_fps=1.0 / self.params.robot.control_period_s)
        self.humanoid = None
        self._camera = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        o = dict(self.defaults)
        unknown = set(options or {}) - set(o)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {sorted(o)}")
        o.update(options or {})
        check_body_state(o["spine_deg"], o["offset_deg"], o["elbow_deg"])
        if o["shoe"] not in self.params.shoes:
            raise ValueError(f"shoe {o['shoe']!r} is not one of {sorted(self.params.shoes)}")
        self.body = BodyState(float(o["spine_deg"]), float(o["offset_deg"]), float(o["elbow_deg"]), o["shoe"])
        push = self.params.push
        self.humanoid = Humanoid(self.params.robot, self.params.shoes, self.body,
                                 seed=int(self.np_random.integers(2 ** 31)))
        if self._camera is not None:
            self._camera.close()
            self._camera = None
        obs = self.humanoid.reset()
        standing = []
        for _ in range(push.standing_steps):
            standing.append(obs[ZMP])
            obs = self.humanoid.step(0.0)
        self.z_ref = np.mean(standing, axis=0)
        phase = o["push_phase_s"]
        if phase is None:
            phase = float(self.np_random.uniform(0.0, push.max_push_delay_s))
        self.humanoid.schedule_push(float(o["force_n"]), float(o["duration_s"]), (1.0, 0.0, 0.0), phase, o["link"])
        self.t, self.e_z, self.fell = 0, 0.0, False
        return self._observation(obs), self._info()

    def _observation(self, obs) -> np.ndarray:
        space = self.observation_space
        return np.clip(np.nan_to_num(obs), space.low, space.high).astype(np.float32)

    def step(self, action):
        if self.humanoid is None:
            raise RuntimeError("call reset() before step()")
        u = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], self.action_space.low[0],
                          self.action_space.high[0]))
        obs = self.humanoid.step(u)
        self.t += 1
        steps = self.params.push.steps
        if self.humanoid.fallen:
            self.fell = True
            cost = ZMP_BOUND_M * (steps - self.t + 1)
        else:
            cost = abs(float(obs[0]) - float(self.z_ref[0]))
        self.e_z += cost
        truncated = not self.fell and self.t >= steps
        return self._observation(obs), -cost, self.fell, truncated, self._info()

    def _info(self) -> dict:
        return {"E_z": self.e_z, "z_ref": self.z_ref.copy(), "fell": self.fell, "body_state": self.body.name,
                "step": self.t}

    def render(self):
        if self.render_mode != "rgb_array" or self.humanoid is None:
            return None
        if self._camera is None:
            from ..robot.rendering import RobotCamera

            self._camera = RobotCamera(self.humanoid, self.params.render)
        return self._camera.frame()

    def close(self):
        if self._camera is not None:
            self._camera.close()
            self._camera = None
