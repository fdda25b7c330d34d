"""Floor 3, controllers: the :class:`Controller` protocol (reset / record / act), the
paper's gradient-based balance controller (compiled, and the paper-style reference), the
None and PD baselines, and the data-collection policies. Imports config and robot; a
controller reaches a model only through the model's own API (``rollout_engine()``,
``rollout``), never by importing it."""

from .base import Controller, HoldController, check_controller
from .ensemble import EnsembleBalanceController, balance_controller_factory
from .gate import PulseCheck, ValidityGate, response_correlation
from .gradient import GradientBalanceController, dpmpb_controller_factory
from .loss import learning_rates
from .multirate import MultiRateController, multirate_controller_factory
from .pd import PDController, pd_filter_steps
from .policies import POLICIES, CollectionPolicy, GradualCollection, ProposedCollection, RandomCollection, make_policy
from .reference import ReferenceGradientController

__all__ = ["Controller", "HoldController", "check_controller", "GradientBalanceController", "EnsembleBalanceController",
           "balance_controller_factory", "ReferenceGradientController", "MultiRateController",
           "multirate_controller_factory",
           "PDController", "pd_filter_steps", "PulseCheck", "ValidityGate", "response_correlation", "dpmpb_controller_factory", "learning_rates", "CollectionPolicy", "RandomCollection",
           "GradualCollection", "ProposedCollection", "POLICIES", "make_policy"]
