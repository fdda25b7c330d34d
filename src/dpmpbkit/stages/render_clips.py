"""Clips of E5's push (ours; on our humanoid or MyoLeg): the first trial of E5 at its body
state filmed twice, with None and with DPMPB (the Proposed model, trained p of that state),
as animated GIFs with the push arrow, the ZMP inside the support polygon and strips of z_x
and theta_ref."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..config import CollectParams, ControlParams, PushParams, RenderParams
from ..control import HoldController, dpmpb_controller_factory
from ..io import write_bytes
from ..loops.render import PushClip, film_push
from ..model import TrainedModel
from ..robot import BodyState, PlantKind
from ..seeding import stream_seed

LABELS = {"none": "None (theta_ref held at 0)", "dpmpb": "DPMPB (Proposed model, trained p)"}


@dataclass
class RenderResult:
    clips: dict[str, PushClip]  # "none", "dpmpb"
    labels: dict[str, str]
    control_period_s: float
    gif_colors: int


def run(seed: int, plant: PlantKind, collect: CollectParams, control: ControlParams, push: PushParams,
        render: RenderParams, model_path: str | Path) -> RenderResult:
    """Film trial 0 of E5 on ``plant`` (the same seeds) with None and with DPMPB."""
    import torch

    torch.set_num_threads(1)
    trained = TrainedModel.load(model_path, plant.name, plant.control_period_s)
    body = BodyState(push.body_state_deg[0], push.body_state_deg[1], 0.0, collect.shoe)
    factories = {"none": HoldController,
                 "dpmpb": dpmpb_controller_factory(trained.model, trained.pb_of(body), control)}
    trial_seed = stream_seed(seed, "push_trials")
    clips = {name: film_push(plant, push, render, body, factory, push.force_n, push.steps, trial_seed)
             for name, factory in factories.items()}
    return RenderResult(clips, dict(LABELS), plant.control_period_s, render.gif_colors)


def composed(result: RenderResult) -> dict:
    """name -> the clip's frames as PIL images (picture, feet inset, strips, caption)."""
    from ..analysis.clips import compose_clip

    return {name: compose_clip(clip, result.labels[name], result.control_period_s)
            for name, clip in result.clips.items()}


def figures(result: RenderResult, times_s=(-0.1, 0.1, 0.3, 0.6, 1.5)) -> dict:
    """A contact sheet: a few frames of each clip side by side (for the notebook)."""
    import numpy as np

    from ..analysis.plotting import plt

    frames = composed(result)
    fig, axes = plt.subplots(len(frames), len(times_s), figsize=(2.6 * len(times_s), 3.1 * len(frames)),
                             squeeze=False, layout="constrained")
    for row, (name, images) in enumerate(frames.items()):
        t = result.clips[name].frame_time_s
        for col, when in enumerate(times_s):
            ax = axes[row, col]
            ax.imshow(np.asarray(images[int(np.argmin(np.abs(t - when)))]))
            ax.set_axis_off()
    return {"push_clips": fig}


def save(result: RenderResult, paths: dict[str, str | Path]) -> None:
    """Each clip as an animated GIF at ``paths[name]``."""
    from ..analysis.clips import gif_bytes

    for name, images in composed(result).items():
        write_bytes(paths[name], gif_bytes(images, result.clips[name].fps, result.gif_colors))
