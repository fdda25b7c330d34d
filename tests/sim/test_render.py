"""Clips and exported MJCF: the overlays are in the pictures, the files load."""

import dataclasses

import mujoco
import numpy as np

from conftest import PARAMS
from dpmpbkit.analysis.clips import check_video_path, clip_bytes, compose_clip, gif_bytes
from dpmpbkit.control import HoldController
from dpmpbkit.loops.render import film_push
from dpmpbkit.robot import BodyState, humanoid_kind
from dpmpbkit.robot.export import body_state_mjcf
from dpmpbkit.robot.rendering import ARROW_RGBA

SMALL = dataclasses.replace(PARAMS.render, width_px=160, height_px=120, fps=10.0)
BODY = BodyState(0.0, 0.0, 0.0, "Hard-Bare")


def _orange(frame: np.ndarray) -> int:
    target = (ARROW_RGBA[:3] * 255).astype(int)
    return int(np.sum(np.all(np.abs(frame.astype(int) - target) < 60, axis=2)))


def test_a_filmed_push_shows_the_arrow_only_while_the_push_acts():
    clip = film_push(humanoid_kind(PARAMS.robot, PARAMS.shoes), PARAMS.push, SMALL, BODY, HoldController, 30.0, 4, seed=1)
    t = clip.frame_time_s
    assert len(clip.frames) == len(t) and t[0] <= -SMALL.before_push_s + 0.1 and t[-1] > 0.6
    during = [f for f, ti in zip(clip.frames, t) if 0.02 < ti < PARAMS.push.duration_s - 0.02]
    before = [f for f, ti in zip(clip.frames, t) if ti < -0.05]
    assert during and before
    assert all(_orange(f) > 5 for f in during) and all(_orange(f) == 0 for f in before)
    assert len(clip.support[0]) >= 4 and np.all(np.isfinite(clip.zmp))
    images = compose_clip(clip, "None", PARAMS.robot.control_period_s)
    assert images[0].size == (160, 120 + int(0.55 * 120))
    data = gif_bytes(images, SMALL.fps, SMALL.gif_colors)
    assert data[:6] == b"GIF89a" and gif_bytes(images, SMALL.fps, SMALL.gif_colors) == data
    video = clip_bytes(images, SMALL.fps, SMALL.gif_colors, ".mp4")
    assert video[4:8] == b"ftyp" and clip_bytes(images, SMALL.fps, SMALL.gif_colors, ".mp4") == video
    _check_mp4_decodes(video, len(images), images[0].size)



def test_myoleg_is_filmed_from_its_side_with_its_feet_and_centre_of_pressure():
    """The camera is the plant's: MyoLeg faces -y, so the view turns with it; the inset's support
    polygon (the foot-floor contacts) and CoP are in MyoLeg's forward/left axes, the CoP inside."""
    from dpmpbkit.robot import myoleg_kind

    kind = myoleg_kind(PARAMS.myoleg)
    push = dataclasses.replace(PARAMS.myoleg_study.push, standing_steps=2)
    clip = film_push(kind, push, SMALL, BodyState(0.0, 0.0, 0.0, "Barefoot"), HoldController, push.force_n, 2, seed=1)
    t = clip.frame_time_s
    during = [_orange(f) for f, ti in zip(clip.frames, t) if 0.02 < ti < push.duration_s - 0.02]
    before = [_orange(f) for f, ti in zip(clip.frames, t) if ti < -0.05]
    assert during and before and min(during) > max(before) + 5  # the arrow, while the push acts
    hull, zmp = clip.support[0], clip.zmp[0]
    assert len(hull) >= 4 and hull[:, 0].max() - hull[:, 0].min() > 0.15  # the feet's length lies forward
    assert hull[:, 0].min() < zmp[0] < hull[:, 0].max() and hull[:, 1].min() < zmp[1] < hull[:, 1].max()
    assert zmp[0] > 0  # standing, the CoP is ahead of the ankles
    assert compose_clip(clip, "None", kind.control_period_s)[0].size == (160, 120 + int(0.55 * 120))

def _check_mp4_decodes(video: bytes, n_frames: int, size) -> None:
    import os
    import tempfile

    import imageio_ffmpeg

    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "c.mp4")
        with open(path, "wb") as fh:
            fh.write(video)
        reader = imageio_ffmpeg.read_frames(path)
        meta = reader.__next__()
        frames = sum(1 for _ in reader)
    w, h = size
    assert tuple(meta["size"]) == (w + w % 2, h + h % 2) and frames == n_frames


def test_a_clip_of_an_unknown_format_is_a_one_line_error():
    import pytest

    assert check_video_path("a.MP4") == ".mp4" and check_video_path("b.gif") == ".gif"
    with pytest.raises(ValueError, match=r"--out clip.avi: a clip is written as .gif or .mp4"):
        check_video_path("clip.avi")


def test_the_exported_mjcf_loads_and_stands_from_its_keyframe(tmp_path):
    path = tmp_path / "robot.xml"
    path.write_text(body_state_mjcf(PARAMS.robot, PARAMS.shoes, BodyState(5.0, -2.0, 0.0, "Soft-Pink")))
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("standing").id)
    pelvis = model.body("pelvis").id
    start = data.qpos[2]
    mujoco.mj_step(model, data, nstep=int(1.0 / model.opt.timestep))
    assert abs(data.xpos[pelvis, 2] - start) < 0.05  # still standing after 1 s
    soft = PARAMS.shoes["Soft-Pink"]
    assert np.allclose(model.geom_solref[model.geom("pad_l0").id], soft.solref)


def test_myoleg_exports_as_mjcf_with_its_edits_and_settled_keyframe(tmp_path):
    """MyoLeg's file carries what the study edits in code (the floor at the pedestal's top, the
    joints held, the lean), and its keyframe is the settled stance: it stays up for a second."""
    from dpmpbkit.robot.export import myoleg_mjcf

    path = tmp_path / "myoleg.xml"
    path.write_text(myoleg_mjcf(PARAMS.myoleg, BodyState(5.0, 1.0, 0.0, "Barefoot")))
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("standing").id)
    mujoco.mj_forward(model, data)
    held = {model.joint(model.eq_obj1id[i]).name for i in range(model.neq)
            if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT and model.eq_obj2id[i] < 0}
    assert model.geom("floor").pos[2] > 0.01
    assert held >= {f"{j}_{side}" for j in PARAMS.myoleg.held_joints for side in ("l", "r")}
    pelvis, start = model.body("pelvis").id, data.xpos[model.body("pelvis").id, 2]
    assert data.ncon > 0  # the feet on the floor
    mujoco.mj_step(model, data, nstep=int(1.0 / model.opt.timestep))
    assert abs(data.xpos[pelvis, 2] - start) < 0.05
