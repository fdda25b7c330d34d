"""What a robot costs to build or stand up, kept per process: the compiled model of an MJCF
with its muscle-length map, and the robot settled in a body state. A robot built or reset
again starts from a copy, which the physics continues bit for bit as it would a new
compile or settle: the numbers are the same, only faster (E9 builds a robot per trial)."""

from __future__ import annotations

import copy
from collections import OrderedDict
from typing import Callable, Hashable

import mujoco
import numpy as np

from . import mjcf
from .layout import N_MUSCLES

SETTLED_KEPT = 64  # settled robots kept (the least recently used is dropped)
_COMPILED: dict[str, tuple] = {}  # MJCF -> (model, its tendon-length map)
_SETTLED: OrderedDict = OrderedDict()  # key of a settle -> MjData after it


def tendon_length_map(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """The model's own muscle-length-vs-ankle-pitch map (roll 0), tabulated."""
    angles = np.linspace(-1.2, 1.2, 2401)
    scratch = mujoco.MjData(model)
    tendons = [model.tendon(n).id for n in mjcf.MUSCLE_NAMES]
    pitch = [model.jnt_qposadr[model.joint(f"ankle_pitch_{side}").id] for side in ("l", "r")]
    lengths = np.empty((angles.size, N_MUSCLES))
    for i, a in enumerate(angles):
        scratch.qpos[pitch] = a
        mujoco.mj_fwdPosition(model, scratch)
        lengths[i] = scratch.ten_length[tendons]
    return angles, lengths


def compiled(xml: str) -> tuple[mujoco.MjModel, np.ndarray, np.ndarray]:
    """A model of its own compiled from ``xml`` (a copy: the caller may write into it), and
    its tendon-length map (angles, lengths)."""
    if xml not in _COMPILED:
        model = mujoco.MjModel.from_xml_string(xml)
        _COMPILED[xml] = (model, *tendon_length_map(model))
    model, angles, lengths = _COMPILED[xml]
    return copy.copy(model), angles, lengths


def settle(key: Hashable, model: mujoco.MjModel, data: mujoco.MjData, stand: Callable[[], None]) -> None:
    """Leave ``data`` as ``stand()`` does: from the copy kept under ``key`` (everything the
    settle depends on) if there is one, else by calling it and keeping a copy."""
    if key in _SETTLED:
        mujoco.mj_copyData(data, model, _SETTLED[key])
        _SETTLED.move_to_end(key)
        return
    stand()
    _SETTLED[key] = copy.copy(data)
    while len(_SETTLED) > SETTLED_KEPT:
        _SETTLED.popitem(last=False)


def forget() -> None:
    """Drop every kept model and settled robot."""
    _COMPILED.clear()
    _SETTLED.clear()
