"""The robot in one body state as a stand-alone MJCF file, for MuJoCo's own viewer or
another simulator: the shoe's sole contact written into the sole pads, and the settled
standing state (the posture, the lean of the calibration offset, the muscle targets of
theta_ref = 0) as the keyframe ``standing`` (MuJoCo's viewer: Simulation > Load key)."""

from __future__ import annotations

import warnings

import mujoco

from ..config import MyoLegParams, RobotParams, ShoeParams
from .body_state import BodyState
from .humanoid import Humanoid


def body_state_mjcf(robot: RobotParams, shoes: dict[str, ShoeParams], body: BodyState, seed: int = 0) -> str:
    """MJCF text of the robot in ``body``, standing (loads with ``mujoco.MjModel.from_xml_path``)."""
    humanoid = Humanoid(robot, shoes, body, seed=seed)
    humanoid.reset()  # stand and settle in the body state
    spec = mujoco.MjSpec.from_string(humanoid.xml)
    spec.modelname = f"dpmpbkit humanoid, {body.label}"
    model = humanoid.model
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name.startswith("pad_"):
            geom = spec.geom(name)
            geom.solref = model.geom_solref[g].tolist()
            geom.solimp = model.geom_solimp[g].tolist()
            geom.friction = model.geom_friction[g].tolist()
            geom.priority = int(model.geom_priority[g])
    key = spec.add_key()
    key.name = "standing"
    key.qpos = humanoid.data.qpos.tolist()
    key.ctrl = humanoid.data.ctrl.tolist()
    spec.compile()
    return spec.to_xml()


def myoleg_mjcf(myoleg: MyoLegParams, body: BodyState, seed: int = 0) -> str:
    """MJCF text of MyoLeg in ``body`` (torso lean; the offset is its controller's), standing: the
    settled state as keyframe ``standing`` with the excitations of that moment (the muscle-length
    controller itself is not in the file). Its meshes stay in the installed myo_sim package."""
    from .myoleg import MyoLeg
    from .myoleg_model import standing_spec

    robot = MyoLeg(myoleg, body, seed)
    robot.reset()
    spec = standing_spec(myoleg, body.spine_pitch_deg, 0.0, 0.0)
    spec.modelname = f"dpmpbkit MyoLeg, {body.label}"
    key = spec.add_key()
    key.name = "standing"
    key.qpos = robot.data.qpos.tolist()
    key.act = robot.data.act.tolist()
    key.ctrl = robot.data.ctrl.tolist()
    with warnings.catch_warnings():  # myo_sim attaches with an empty prefix (harmless here: the file loads)
        warnings.simplefilter("ignore")
        spec.compile()
        return spec.to_xml()
