"""Pictures of the robot with MuJoCo's offscreen renderer, with what makes the small motion
visible drawn into the scene: the push force as an arrow while it acts, the ZMP as a red
disc and the support polygon (the hull of the plant's support points: the sole pads, or
MyoLeg's foot-floor contacts) on the floor.

The OpenGL backend is MuJoCo's ``MUJOCO_GL``: ``dpmpbkit`` sets it to ``egl`` (headless)
unless it is set already; if no EGL context can be made, OSMesa is tried.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..config import RenderParams

ARROW_RGBA = np.array([1.0, 0.55, 0.0, 1.0], dtype=np.float32)
ZMP_RGBA = np.array([0.85, 0.05, 0.05, 1.0], dtype=np.float32)
SUPPORT_RGBA = np.array([0.1, 0.6, 0.2, 1.0], dtype=np.float32)
ARROW_LENGTH_M = 0.45  # the arrow's length while a push acts (its direction is the force's)


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """mujoco.Renderer on the configured backend; OSMesa when EGL fails."""
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as first:  # no EGL device here: MuJoCo's software OpenGL instead
        from mujoco.rendering.classic import gl_context

        try:
            from mujoco.osmesa import GLContext
            gl_context.GLContext = GLContext
            return mujoco.Renderer(model, height, width)
        except Exception as second:
            raise RuntimeError(f"no offscreen OpenGL: EGL failed ({first}); OSMesa failed ({second}). "
                               "Install libegl1 or libosmesa6") from None


def _add(scene: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        return None
    scene.ngeom += 1
    return scene.geoms[scene.ngeom - 1]


def _connector(scene, kind, width: float, a, b, rgba) -> None:
    geom = _add(scene)
    if geom is None:
        return
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
    mujoco.mjv_connector(geom, kind, width, np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))


def _turn(o, a, b) -> float:
    """z of (a - o) x (b - o): > 0 for a left turn."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _support_hull(points_xy: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.round(points_xy, 6)))

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and _turn(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1]).reshape(-1, 2)


class RobotCamera:
    """Renders a plant (:class:`~dpmpbkit.robot.Plant`: our humanoid or MyoLeg) from the side,
    with the overlays; ``kind`` says where it looks and which way the robot faces."""

    def __init__(self, plant, render: RenderParams, kind):
        self.plant = plant
        self.renderer = make_renderer(plant.model, render.width_px, render.height_px)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = render.camera_distance_m
        fx, fy = kind.forward_xy
        # render.camera_azimuth_deg is for a robot facing +x; turned with the robot's forward
        self.camera.azimuth = render.camera_azimuth_deg + (math.degrees(math.atan2(fy, fx)) if (fx, fy) != (1.0, 0.0) else 0.0)
        self.camera.elevation = render.camera_elevation_deg
        self.camera.lookat[:] = kind.camera_lookat_m
        self._to_robot = None if (fx, fy) == (1.0, 0.0) else np.array([[fx, fy], [-fy, fx]])  # world x-y -> forward, left
        self._floor_z = float(plant.model.geom("floor").pos[2])

    def frame(self) -> np.ndarray:
        """An RGB picture (height, width, 3) of the robot now."""
        return self._render(self.renderer, self.camera)

    def support(self) -> tuple[np.ndarray, np.ndarray]:
        """(the support polygon's corners (K, 2), the ZMP (2,)) now, m on the floor in the robot's
        (forward, left) axes about the world's origin."""
        hull, zmp = _support_hull(self.plant.support_points_xy()), self.plant.zmp_true()
        if self._to_robot is None:
            return hull, zmp
        return hull @ self._to_robot.T, self._to_robot @ zmp

    def _render(self, renderer, camera) -> np.ndarray:
        data = self.plant.data
        renderer.update_scene(data, camera)
        scene = renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False  # a shadow of the arrow on the floor reads as a 2nd push
        hull = _support_hull(self.plant.support_points_xy())
        z0 = self._floor_z
        for a, b in zip(hull, np.roll(hull, -1, axis=0)):
            _connector(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.004, (*a, z0 + 0.003), (*b, z0 + 0.003), SUPPORT_RGBA)
        zmp = self.plant.zmp_true()
        if np.all(np.isfinite(zmp)):
            _connector(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, 0.025, (*zmp, z0 + 0.0), (*zmp, z0 + 0.008), ZMP_RGBA)
        force = data.xfrc_applied[:, :3]
        for body in np.flatnonzero(np.linalg.norm(force, axis=1) > 0):
            tip = data.xipos[body]
            direction = force[body] / np.linalg.norm(force[body])
            _connector(scene, mujoco.mjtGeom.mjGEOM_ARROW, 0.03, tip - ARROW_LENGTH_M * direction, tip, ARROW_RGBA)
        return renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()
