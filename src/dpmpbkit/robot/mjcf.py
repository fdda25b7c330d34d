"""MJCF of our musculoskeletal humanoid.

No public model of Musashi exists, so this is our own human-scale body (about 60 kg,
1.65 m). Its legs are rigid from hip to ankle (hip and knee are not moved in the paper's
experiments); each ankle has a pitch and a roll joint that are moved **only** by six
pull-only muscles on spatial tendons between the shank and the foot. The spine pitch
and the elbow pitch joints are held by stiff position servos (posture of the upper
body). Each foot stands on six small spherical sole pads, each inside a ``touch`` site:
these are the 12 load cells the ZMP is computed from.

Sign conventions (all angles in radians inside the code):

* ankle pitch ``q > 0``: the shank leans forward (+x) relative to a flat foot;
* spine pitch ``> 0``: the torso leans forward;
* elbow pitch ``< 0``: the forearm swings forward (posture U is -60 deg).

The muscle parameters (stiffness, damping, force limit) and the servo gains are written
in from :class:`dpmpbkit.config.RobotParams`; the body-state parameters (servo targets,
calibration offset, shoe) are set at run time by :class:`dpmpbkit.robot.Humanoid`.
"""

from __future__ import annotations

import math

# Geometry of the body, in metres. Fixed by design, not by params.yaml: changing it is
# building another robot.
ANKLE_HEIGHT = 0.08
FOOT_HALF_WIDTH_Y = 0.10  # lateral position of each foot's centre line
PAD_RADIUS = 0.01
PAD_X = (-0.14, 0.0, 0.14)  # heel, middle, toe rows of load cells (x from the ankle)
PAD_Y = (-0.04, 0.04)
MUSCLE_ANGLES_DEG = (30.0, 90.0, 150.0, 210.0, 270.0, 330.0)
MUSCLE_SHANK_Z = 0.25  # origin of the muscles on the shank, above the ankle
MUSCLE_FOOT_Z = -0.03  # insertion on the foot, below the ankle
SIDES = ("l", "r")

# the links (bodies) of the robot, any of which a push can act on
LINKS = ("pelvis", "leg_l", "foot_l", "leg_r", "foot_r", "torso", "chest", "upper_arm_l", "forearm_l", "upper_arm_r",
         "forearm_r")


def check_link(link: str) -> None:
    """ValueError unless ``link`` is a link of the robot that a push can act on."""
    if link not in LINKS:
        raise ValueError(f"link {link}: no such link (the robot's links are {', '.join(LINKS)})")


MUSCLE_NAMES = tuple(f"muscle_{side}{i}" for side in SIDES for i in range(len(MUSCLE_ANGLES_DEG)))
LOAD_CELL_NAMES = tuple(
    f"load_cell_{side}{i}" for side in SIDES for i in range(len(PAD_X) * len(PAD_Y))
)


def build_mjcf(
    *,
    timestep_s: float,
    muscle_stiffness_n_per_m: float,
    muscle_damping_ns_per_m: float,
    muscle_max_tension_n: float,
    muscle_moment_arm_m: float,
    servo_stiffness_nm_per_rad: float,
    servo_damping_nms_per_rad: float,
) -> str:
    """Return the MJCF text of the humanoid with the given muscle and servo constants."""
    k = muscle_stiffness_n_per_m
    b = muscle_damping_ns_per_m
    r = muscle_moment_arm_m

    def foot(side: str, y: float) -> str:
        pads = []
        n = 0
        for px in PAD_X:
            for py in PAD_Y:
                pz = -ANKLE_HEIGHT + PAD_RADIUS
                pads.append(
                    f'<geom name="pad_{side}{n}" class="pad" pos="{px} {py} {pz}"/>'
                    f'<site name="load_cell_{side}{n}" class="load_cell" pos="{px} {py} {pz}"/>'
                )
                n += 1
        sites = []
        for i, a in enumerate(MUSCLE_ANGLES_DEG):
            x, yy = r * math.cos(math.radians(a)), r * math.sin(math.radians(a))
            sites.append(f'<site name="ins_{side}{i}" class="muscle_site" pos="{x:.6f} {yy:.6f} {MUSCLE_FOOT_Z}"/>')
        return f"""
        <body name="foot_{side}" pos="0 0 {-(0.84 - ANKLE_HEIGHT) + 0.0}">
          <joint name="ankle_pitch_{side}" class="ankle" axis="0 -1 0"/>
          <joint name="ankle_roll_{side}" class="ankle" axis="1 0 0"/>
          <geom name="sole_{side}" type="box" size="0.155 0.055 0.02" pos="0 0 {-ANKLE_HEIGHT + 2 * PAD_RADIUS + 0.02}" mass="1.4" contype="0" conaffinity="0" rgba="0.3 0.3 0.35 1"/>
          {''.join(pads)}
          {''.join(sites)}
        </body>"""

    def leg(side: str, y: float) -> str:
        sites = []
        for i, a in enumerate(MUSCLE_ANGLES_DEG):
            x, yy = r * math.cos(math.radians(a)), r * math.sin(math.radians(a))
            z = -(0.84 - ANKLE_HEIGHT) + MUSCLE_SHANK_Z
            sites.append(f'<site name="org_{side}{i}" class="muscle_site" pos="{x:.6f} {yy:.6f} {z}"/>')
        return f"""
      <body name="leg_{side}" pos="0 {y} -0.08">
        <geom name="thigh_{side}" type="capsule" fromto="0 0 0 0 0 -0.40" size="0.06" mass="5.0"/>
        <geom name="shank_{side}" type="capsule" fromto="0 0 -0.40 0 0 -0.70" size="0.045" mass="2.0"/>
        {''.join(sites)}
        {foot(side, y)}
      </body>"""

    def arm(side: str, y: float) -> str:
        return f"""
          <body name="upper_arm_{side}" pos="0 {y} 0.12">
            <geom name="upper_arm_{side}" type="capsule" fromto="0 0 0 0 0 -0.28" size="0.04" mass="2.0"/>
            <body name="forearm_{side}" pos="0 0 -0.28">
              <joint name="elbow_pitch_{side}" class="servo_joint" range="-2.4 0.1"/>
              <geom name="forearm_{side}" type="capsule" fromto="0 0 0 0 0 -0.26" size="0.035" mass="1.4"/>
            </body>
          </body>"""

    tendons = []
    actuators = []
    for side in SIDES:
        for i in range(len(MUSCLE_ANGLES_DEG)):
            name = f"muscle_{side}{i}"
            tendons.append(
                f'<spatial name="{name}" width="0.004" rgba="0.8 0.2 0.2 1">'
                f'<site site="org_{side}{i}"/><site site="ins_{side}{i}"/></spatial>'
            )
            actuators.append(
                f'<general name="{name}" tendon="{name}" gaintype="fixed" gainprm="{k}" '
                f'biastype="affine" biasprm="0 {-k} {-b}" forcelimited="true" '
                f'forcerange="{-muscle_max_tension_n} 0"/>'
            )
    for joint in ("spine_pitch", "elbow_pitch_l", "elbow_pitch_r"):
        actuators.append(
            f'<position name="{joint}" joint="{joint}" kp="{servo_stiffness_nm_per_rad}" '
            f'kv="{servo_damping_nms_per_rad}"/>'
        )
    sensors = "".join(f'<touch name="{n}" site="{n}"/>' for n in LOAD_CELL_NAMES)

    return f"""<mujoco model="dpmpbkit_humanoid">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep_s}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" density="0" rgba="0.75 0.72 0.65 1"/>
    <default class="pad">
      <geom type="sphere" size="{PAD_RADIUS}" contype="1" conaffinity="0" condim="3" mass="0.02" rgba="0.1 0.1 0.1 1"/>
    </default>
    <default class="load_cell">
      <site type="sphere" size="{PAD_RADIUS * 1.6}" rgba="0 0.6 0.9 0.3"/>
    </default>
    <default class="muscle_site">
      <site type="sphere" size="0.006" rgba="0.8 0.2 0.2 1"/>
    </default>
    <default class="ankle">
      <joint type="hinge" range="-1.2 1.2" damping="0.5" armature="0.05"/>
    </default>
    <default class="servo_joint">
      <joint type="hinge" axis="0 1 0" damping="1.0" armature="0.01"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1" contype="0" conaffinity="1" condim="3" rgba="0.85 0.85 0.8 1"/>
    <light pos="0 -3 4" dir="0 0.6 -0.8"/>
    <body name="pelvis" pos="0 0 0.92">
      <freejoint name="base"/>
      <geom name="pelvis" type="box" size="0.10 0.16 0.08" mass="11.0"/>
      {leg('l', FOOT_HALF_WIDTH_Y)}
      {leg('r', -FOOT_HALF_WIDTH_Y)}
      <body name="torso" pos="0 0 0.10">
        <joint name="spine_pitch" class="servo_joint" range="-0.6 0.6"/>
        <geom name="abdomen" type="box" size="0.09 0.14 0.14" pos="0 0 0.14" mass="12.5"/>
        <body name="chest" pos="0 0 0.34">
          <geom name="chest" type="box" size="0.11 0.17 0.12" mass="8.5"/>
          <geom name="head" type="sphere" size="0.10" pos="0 0 0.26" mass="4.5"/>
          {arm('l', 0.22)}
          {arm('r', -0.22)}
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    {''.join(tendons)}
  </tendon>
  <actuator>
    {''.join(actuators)}
  </actuator>
  <sensor>
    {sensors}
  </sensor>
</mujoco>
"""
