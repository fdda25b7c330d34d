"""Floor 4, the model: DPMPB (the network), its compiled rollout engine, training of W and
the p_k, the online PB adapter, and :class:`TrainedModel` (the typed model file). Imports
config, io, robot and data."""

from .artifact import TrainedModel
from .dpmpb import DPMPB
from .engine import RolloutEngine
from .online import (EnsemblePBAdapter, OnlinePBAdapter, PBPrior, online_adapter, pb_priors,
                     trained_online_adapter)
from .training import TrainingDiverged, TrainResult, evaluate, train_dpmpb
from .warmup import warm_up

__all__ = ["DPMPB", "RolloutEngine", "warm_up", "OnlinePBAdapter", "EnsemblePBAdapter", "PBPrior", "online_adapter",
           "pb_priors", "trained_online_adapter", "TrainedModel", "TrainResult", "TrainingDiverged", "evaluate",
           "train_dpmpb"]
