"""MuJoCo's own view of the feet's contact, to check the load cells against."""

from __future__ import annotations

import mujoco
import numpy as np


def contact_cop(humanoid) -> np.ndarray:
    """Centre of pressure (m, world x-y) from MuJoCo's floor contact forces on ``humanoid``."""
    m, d = humanoid.model, humanoid.data
    floor = m.geom("floor").id
    wrench = np.zeros(6)
    total, moment = 0.0, np.zeros(2)
    for i in range(d.ncon):
        c = d.contact[i]
        if floor not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, wrench)
        world = c.frame.reshape(3, 3).T @ wrench[:3]
        fz = abs(world[2])
        total += fz
        moment += fz * c.pos[:2]
    if total <= 1e-9:
        return np.full(2, np.nan)
    return moment / total
