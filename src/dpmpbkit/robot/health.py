"""Whether a MuJoCo simulation is still physics: shared by every plant (our humanoid, MyoLeg)."""

from __future__ import annotations

import mujoco
import numpy as np

# MuJoCo's warnings that mean the simulation is no longer physics (it resets the state by
# itself on a bad acceleration, so the pose alone cannot tell).
DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                       mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_CONTACTFULL,
                       mujoco.mjtWarning.mjWARN_CNSTRFULL)
MAX_SPEED = 100.0  # m/s or rad/s: no body of a standing, pushed or falling robot moves this fast


def diverged(data: mujoco.MjData) -> bool:
    """True on any of MuJoCo's divergence warnings, a non-finite position, velocity or
    acceleration, or an absurd speed."""
    warned = any(data.warning[w].number > 0 for w in DIVERGENCE_WARNINGS)
    finite = np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all() and np.isfinite(data.qacc).all()
    return bool(warned or not finite or np.abs(data.qvel).max() > MAX_SPEED)
