"""The settings of an E9 design's controller and online adaptation (ours or the paper's)."""

from __future__ import annotations

import dataclasses

from .experiments import GeneralisationParams
from .sections import ControlParams, OnlineParams


def design_settings(generalisation: GeneralisationParams, run: str, control: ControlParams, online: OnlineParams
                    ) -> tuple[ControlParams, OnlineParams, float]:
    """The balance controller's and the online adaptation's settings of the E9 designs whose
    model is training run ``run``, and the weight of the prior on their online p: the
    paper's (``control``, ``online``, 0) unless ``generalisation`` names ``run`` (ours)."""
    g = generalisation
    return (dataclasses.replace(control, n_epoch=g.control_epochs.get(run, control.n_epoch)),
            dataclasses.replace(online, n_epoch=g.online_epochs.get(run, online.n_epoch)),
            g.online_pb_prior.get(run, 0.0))
