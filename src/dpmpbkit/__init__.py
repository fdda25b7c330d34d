"""dpmpbkit: balance control of a simulated musculoskeletal humanoid with a deep predictive
model with parametric bias (DPMPB). ``python -m dpmpbkit --help``; README for the layers."""

import os

# Offscreen rendering (robot/rendering.py) without a display: MuJoCo picks its OpenGL
# backend when it is first imported, so this must come before any import of mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
