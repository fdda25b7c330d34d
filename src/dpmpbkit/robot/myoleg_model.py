"""MyoLeg's model for the study (E11): ``myo_sim``'s MjSpec edited in code (never copied),
what it is called, what body states it takes, the labels of its state."""

from __future__ import annotations

import math
import warnings
from functools import lru_cache

import mujoco
import numpy as np

from ..config import MyoLegParams
from .body_state import BodyState

ROBOT_NAME = "myoleg"
SIDES = ("l", "r")
LINKS = ("torso", "pelvis", "femur_l", "femur_r", "tibia_l", "tibia_r")
FORWARD_LEFT_UP = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # robot axes in world
CAMERA_LOOKAT_M = (0.0, -0.06, 0.8)  # a camera's aim: below the whole body's centre of mass (0.92 m up)
LEAN_RANGE_DEG = (-10.0, 10.0)  # torso lean (hip flexion) this plant was measured to stand in
OFFSET_RANGE_DEG = (-1.5, 1.5)  # ankle offset: 1.7 cm/deg of standing CoP; +-1.5 deg stood at lean 0
FOOT_BODIES = tuple(f"{b}_{s}" for b in ("calcn", "toes") for s in SIDES)
LENGTH_TABLE_RAD = np.linspace(-0.5, 0.5, 201)  # ankle angles of the l_target table
SUPPORT_AHEAD_M = 0.163  # the foot's contact points reach this far ahead of the ankle (4 cm behind it)


def state_labels(myoleg: MyoLegParams) -> tuple[str, ...]:
    """Labels of s on MyoLeg: z_x, z_y, f_<muscle>_<side>..., l_<muscle>_<side>..."""
    names = [f"{m}_{s}" for s in SIDES for m in myoleg.state_muscles]
    return ("z_x", "z_y") + tuple(f"f_{n}" for n in names) + tuple(f"l_{n}" for n in names)


def check_body_state(myoleg: MyoLegParams, body: BodyState) -> None:
    """ValueError naming what MyoLeg cannot take: a lean or offset it was not measured to
    stand in, an elbow angle (it has no arms), another floor."""
    for name, value, (low, high) in (("torso lean", body.spine_pitch_deg, LEAN_RANGE_DEG),
                                     ("ankle offset", body.ankle_offset_deg, OFFSET_RANGE_DEG)):
        if not low <= value <= high:
            raise ValueError(f"{name} {value:g} deg (must be in [{low:g}, {high:g}] deg for MyoLeg)")
    if body.elbow_pitch_deg != 0:
        raise ValueError(f"elbow pitch {body.elbow_pitch_deg:g} deg: MyoLeg has no arms (must be 0)")
    if body.shoe != myoleg.floor:
        raise ValueError(f"shoe {body.shoe!r}: MyoLeg stands on its one floor {myoleg.floor!r}")


def _spec(model_name: str):
    try:
        import myo_sim
    except ImportError:
        raise ValueError("MyoLeg needs the myo_sim package: pip install myo-sim==0.2.3") from None

    try:
        with warnings.catch_warnings():  # myo_sim attaches with an empty prefix (harmless)
            warnings.simplefilter("ignore")
            return myo_sim.load_spec(model_name)
    except (FileNotFoundError, ValueError, KeyError) as exc:
        raise ValueError(f"myoleg.model {model_name!r}: myo_sim cannot load it ({exc})") from None


def standing_spec(myoleg: MyoLegParams, lean_deg: float, load_kg: float, load_forward_m: float) -> mujoco.MjSpec:
    """myo_sim's MyoLeg as an MjSpec set up for standing (see the module's text)."""
    spec = _spec(myoleg.model)
    floor = spec.geom("floor")
    for geom in spec.geoms:  # the pedestal: a cylinder of the world whose top is at z = 0.015
        if geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER and geom.parent.name == "world":
            top = geom.pos[2] + geom.size[1]
            geom.contype = geom.conaffinity = 0
    floor.pos = [0.0, 0.0, top]
    floor.solref = list(myoleg.floor_solref)
    if floor.material and spec.material(floor.material) is not None:  # visual only: its 1 % mirror pass
        spec.material(floor.material).reflectance = 0.0  # would double a picture's cost on software OpenGL
    stance = {"hip_flexion": myoleg.stance.hip_rad + math.radians(lean_deg), "knee_angle": myoleg.stance.knee_rad}
    for side in SIDES:
        for joint in myoleg.held_joints:
            if spec.joint(f"{joint}_{side}") is None:
                raise ValueError(f"myoleg.held_joints: {myoleg.model} has no joint {joint}_{side}")
            spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=f"{joint}_{side}",
                              data=[stance.get(joint, 0.0)] + [0.0] * 11)
    if load_kg > 0:  # the torso's frame: x forward, y up
        load = spec.body("torso").add_body(name="load", pos=[load_forward_m, myoleg.load_height_m, 0.0])
        load.mass, load.inertia, load.explicitinertial = load_kg, [0.01 * load_kg] * 3, True
    spec.option.timestep = myoleg.timestep_s
    return spec


@lru_cache(maxsize=16)
def compiled(myoleg: MyoLegParams, lean_deg: float, load_kg: float, load_forward_m: float) -> mujoco.MjModel:
    """MyoLeg set up for standing (:func:`standing_spec`), compiled; kept per process."""
    spec = standing_spec(myoleg, lean_deg, load_kg, load_forward_m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = spec.compile()
    for muscle in myoleg.ankle_muscles:
        for side in SIDES:
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{muscle}_{side}") < 0:
                raise ValueError(f"myoleg.ankle_muscles: {myoleg.model} has no muscle {muscle}_{side}")
    return model
