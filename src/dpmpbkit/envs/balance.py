"""The robot as a Gymnasium environment: one step per control period, the paper's push.

An episode is one push trial as in :func:`dpmpbkit.loops.push_test`: the robot is stood
up in its body state, stands ``push.standing_steps`` control periods at theta_ref = 0 (the
mean ZMP there is z^ref), then is pushed (force, link, duration; at a seeded phase within
the first control period unless ``options["push_phase_s"]`` says otherwise) and the
agent chooses theta_ref every control period for ``push.steps`` steps.

* observation: s = (z, f, l), 26 values on both plants (ZMP m, then the state muscles' tensions N and lengths m: 12 each),
  in honest bounds (:func:`state_bounds`: what the sensors can read); with
  ``normalize_obs=True`` mapped linearly from those bounds to [-1, 1];
* action: one value in [-1, 1] (the convention of Gymnasium and stable-baselines3), mapped
  linearly to theta_ref in the collection's bounds ``collect.theta_min_rad`` ..
  ``theta_max_rad`` (-1 -> theta_min, 0 -> their middle, 1 -> theta_max); ``info["theta_ref"]``
  is the command applied (rad). :meth:`BalanceEnv.action_of` maps a theta_ref back;
* reward: -|z_x - z_x^ref| (m), so the return is -E_z of the paper's push tests while the
  robot stands; a fall ends the episode (``terminated``) and costs the ZMP bound for every
  step left, as E_z counts it;
* info: ``E_z`` so far (m), ``z_ref`` (m), ``fell``, ``body_state``, ``step``, ``theta_ref`` (rad),
  ``s`` (the reading in SI units, before clipping and normalising); at reset also
  ``standing``, the readings of the standing steps (what a controller's ``record`` gets).
  :class:`DesignAgent` runs any of the study's controllers (:mod:`dpmpbkit.controllers`) in the
  environment through them.

Edges: ``step`` after the episode ended (terminated or truncated) raises RuntimeError until
the next ``reset``; an action must have the action space's shape (1,), a numeric dtype and
a finite value, else ValueError; reset options meet the rules of the params.yaml keys (and
so of the command line's flags) they stand for, and ``push_phase_s`` must lie within the
episode, else ValueError naming the option.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..analysis.metrics import ZMP_BOUND_M
from ..config import ConfigError, Params, load_params, replace_checked
from ..robot import ZMP, BodyState
from ..study import study_of

# reset option -> the params.yaml key whose rule it meets
PUSH_OPTIONS = {"force_n": "force_n", "duration_s": "duration_s", "link": "link"}
ANGLE_OPTIONS = ("spine_deg", "offset_deg", "elbow_deg")


def state_bounds(robot) -> tuple[np.ndarray, np.ndarray]:
    """What s = (z, f, l) of ``robot`` (a :class:`~dpmpbkit.robot.Plant`) can read, (low, high):
    its own ``sensor_bounds()``. Readings outside (a robot falling over) are clipped into them."""
    return robot.sensor_bounds()


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
        raise ValueError(f"reset option {name} {value!r}: must be a finite number")
    return float(value)


class BalanceEnv(gym.Env):
    """Push recovery of the simulated musculoskeletal humanoid (``dpmpbkit/Balance-v0``), or of
    MyoLeg with ``robot="myoleg"`` (``dpmpbkit/MyoLegBalance-v0``; E11's sections of params.yaml).

    ``reset(seed=..., options={...})`` options (all optional): ``spine_deg``,
    ``offset_deg``, ``elbow_deg``, ``shoe``, ``force_n``, ``link``, ``duration_s``,
    ``push_phase_s``. Without them the episode uses ``params.push`` at the body state
    given to the constructor. ``normalize_obs``: observations in [-1, 1] (module docstring).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, params: Params | str = "params.yaml", spine_deg: float = 0.0, offset_deg: float = 0.0,
                 elbow_deg: float = 0.0, shoe: str | None = None, render_mode: str | None = None,
                 normalize_obs: bool = False, robot: str = "humanoid"):
        self.params = load_params(params) if isinstance(params, str) else params
        self.study = study_of(robot, self.params)
        self.plant = self.study.plant
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: only 'rgb_array' (or None)")
        self.render_mode = render_mode
        push = self.study.push
        self.defaults = {"spine_deg": spine_deg, "offset_deg": offset_deg, "elbow_deg": elbow_deg,
                         "shoe": shoe or self.study.collect.shoe, "force_n": push.force_n,
                         "link": push.link, "duration_s": push.duration_s, "push_phase_s": None}
        self.plant.check_body_state(BodyState(spine_deg, offset_deg, elbow_deg, self.defaults["shoe"]))
        c = self.study.collect
        self.theta_bounds = (float(c.theta_min_rad), float(c.theta_max_rad))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        probe = self.plant(BodyState(0.0, 0.0, 0.0, self.defaults["shoe"]), 0)
        self.state_low, self.state_high = state_bounds(probe)  # the sensors' range, in SI units
        self.normalize_obs = bool(normalize_obs)
        if self.normalize_obs:
            self.observation_space = spaces.Box(-1.0, 1.0, shape=(len(self.state_low),), dtype=np.float32)
        else:
            self.observation_space = spaces.Box(self.state_low.astype(np.float32), self.state_high.astype(np.float32),
                                                dtype=np.float32)
        self.metadata = dict(self.metadata, render_fps=1.0 / self.plant.control_period_s)
        self.humanoid = None
        self._camera = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        o = dict(self.defaults)
        unknown = set(options or {}) - set(o)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {sorted(o)}")
        o.update(options or {})
        push = self._checked(o)
        self.body = BodyState(o["spine_deg"], o["offset_deg"], o["elbow_deg"], o["shoe"])
        self.humanoid = None  # until this reset succeeds: a failed reset leaves no episode to step
        if self._camera is not None:
            self._camera.close()
            self._camera = None
        robot = self.plant(self.body, int(self.np_random.integers(2 ** 31)))
        obs = robot.reset()
        standing_s = []
        for _ in range(push.standing_steps):
            standing_s.append(obs)
            obs = robot.step(0.0)
        self.humanoid = robot
        self.z_ref = np.mean([x[ZMP] for x in standing_s], axis=0)
        phase = o["push_phase_s"]
        if phase is None:
            phase = float(self.np_random.uniform(0.0, push.max_push_delay_s))
        self.humanoid.schedule_push(push.force_n, push.duration_s, (1.0, 0.0, 0.0), phase, push.link)
        self.t, self.e_z, self.fell, self.ended, self.theta_ref = 0, 0.0, False, False, 0.0
        self.s = np.asarray(obs, dtype=float).copy()
        return self._observation(obs), {**self._info(), "standing": [np.asarray(x, dtype=float) for x in standing_s]}

    def _checked(self, o: dict):
        """The options ``o`` checked in place (angles and phase as floats); returns the push
        params they give. The push options meet the rules of their params.yaml keys."""
        for name in ANGLE_OPTIONS:
            o[name] = _number(name, o[name])
        try:
            self.plant.check_body_state(BodyState(o["spine_deg"], o["offset_deg"], o["elbow_deg"], o["shoe"]))
        except ValueError as exc:
            raise ValueError(f"reset options: {exc}") from None
        try:
            push = replace_checked(self.study.push, "push", **{key: o[name] for name, key in PUSH_OPTIONS.items()})
            if push.link not in self.plant.links:
                raise ValueError(f"link {push.link}: no such link (the robot's links are {', '.join(self.plant.links)})")
        except (ConfigError, ValueError) as exc:
            text = str(exc)
            for name, key in PUSH_OPTIONS.items():
                if text.startswith(f"push.{key}:") or text.startswith(f"{key} "):
                    rule = text.split(":", 1)[1].strip()
                    raise ValueError(f"reset option {name} {o[name]!r}: {rule} (the rule of push.{key})") from None
            raise ValueError(f"reset options: {text}") from None
        if o["push_phase_s"] is not None:
            o["push_phase_s"] = phase = _number("push_phase_s", o["push_phase_s"])
            episode_s = push.steps * self.plant.control_period_s
            if not 0.0 <= phase < episode_s:
                raise ValueError(f"reset option push_phase_s {phase:g}: must be in [0, {episode_s:g}) s, within the "
                                 f"episode's {push.steps} control steps (else the push never comes)")
        return push

    def _observation(self, obs) -> np.ndarray:
        s = np.clip(np.nan_to_num(obs), self.state_low, self.state_high)
        if self.normalize_obs:
            s = 2.0 * (s - self.state_low) / (self.state_high - self.state_low) - 1.0
        return np.clip(s, self.observation_space.low, self.observation_space.high).astype(np.float32)

    def theta_ref_of(self, action) -> float:
        """theta_ref (rad) of a normalised action in [-1, 1] (clipped into it)."""
        low, high = self.theta_bounds
        a = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        return low + 0.5 * (a + 1.0) * (high - low)

    def action_of(self, theta_ref: float) -> np.ndarray:
        """The normalised action that commands ``theta_ref`` (rad; clipped into the bounds)."""
        low, high = self.theta_bounds
        return np.array([np.clip(2.0 * (theta_ref - low) / (high - low) - 1.0, -1.0, 1.0)], dtype=np.float32)

    def step(self, action):
        if self.humanoid is None:
            raise RuntimeError("call reset() before step()")
        if self.ended:
            raise RuntimeError("the episode has ended (terminated or truncated): call reset() before step()")
        a = np.asarray(action)
        if a.shape != self.action_space.shape or a.dtype.kind not in "fiu":
            raise ValueError(f"action {action!r}: must be an array of shape {self.action_space.shape} of numbers "
                             f"(got shape {a.shape}, dtype {a.dtype})")
        if not np.isfinite(a).all():
            raise ValueError(f"action {action!r}: must be finite")
        u = self.theta_ref_of(a)
        obs = self.humanoid.step(u)
        self.theta_ref, self.s = u, np.asarray(obs, dtype=float).copy()
        self.t += 1
        steps = self.study.push.steps
        if self.humanoid.fallen:
            self.fell = True
            cost = ZMP_BOUND_M * (steps - self.t + 1)
        else:
            cost = abs(float(obs[0]) - float(self.z_ref[0]))
        self.e_z += cost
        truncated = not self.fell and self.t >= steps
        self.ended = self.fell or truncated
        return self._observation(obs), -cost, self.fell, truncated, self._info()

    def _info(self) -> dict:
        return {"E_z": self.e_z, "z_ref": self.z_ref.copy(), "fell": self.fell, "body_state": self.body.name,
                "step": self.t, "theta_ref": self.theta_ref, "s": self.s.copy()}

    def render(self):
        if self.render_mode != "rgb_array" or self.humanoid is None:
            return None
        if self._camera is None:
            from ..robot.rendering import RobotCamera

            self._camera = RobotCamera(self.humanoid, self.params.render, self.plant)
        return self._camera.frame()

    def close(self):
        if self._camera is not None:
            self._camera.close()
            self._camera = None


class DesignAgent:
    """One of the study's controllers acting in a :class:`BalanceEnv`: ``factory`` makes a
    controller per episode (e.g. ``controllers.load("pd_tuned", params).at(body, seed)``; a
    learned design's p belongs to one body state). ``reset(info)`` after ``env.reset``: the
    controller meets the standing steps as in ``push_test``; ``act(info)`` gives the env's
    normalised action for the latest reading."""

    def __init__(self, env: BalanceEnv, factory):
        self.env, self.factory, self.controller = env, factory, None

    def reset(self, info: dict) -> None:
        self.controller = self.factory()
        self.controller.reset(info["z_ref"])
        for s in info["standing"]:
            self.controller.record(s, 0.0)

    def act(self, info: dict) -> np.ndarray:
        if self.controller is None:
            raise RuntimeError("DesignAgent.reset(info) first, with the info of env.reset")
        return self.env.action_of(float(self.controller.act(info["s"])))
