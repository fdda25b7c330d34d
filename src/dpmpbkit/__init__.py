"""dpmpbkit: balance control of a simulated musculoskeletal humanoid with a deep predictive
model with parametric bias (DPMPB). ``python -m dpmpbkit --help``; README for the layers."""

import os

from .numerics import pin as _pin_numerics

_pin_numerics()  # the same numbers on any x86-64 machine with AVX2 and FMA (dpmpbkit.numerics)

# A pipeline stage (tools/run_notebook.py) names the working copy whose code it must run: a
# copy of the project sharing one venv would otherwise import the folder the editable
# install points to.
if os.environ.get("DPMPBKIT_SOURCE") and (os.path.realpath(os.path.dirname(os.path.dirname(__file__)))
                                          != os.path.realpath(os.environ["DPMPBKIT_SOURCE"])):
    raise ImportError(f"dpmpbkit was imported from {os.path.dirname(__file__)}, but this stage runs in the working "
                      f"copy {os.environ['DPMPBKIT_SOURCE']} (DPMPBKIT_SOURCE): put that copy's src first on "
                      f"PYTHONPATH (tools/run_notebook.py does)")

# Offscreen rendering (robot/rendering.py) without a display: MuJoCo picks its OpenGL
# backend when it is first imported, so this must come before any import of mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
