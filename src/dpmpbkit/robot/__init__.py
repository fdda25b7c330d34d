"""Floor 2, the robots the study drives, behind one plant protocol (:mod:`.plant`: ``PlantKind``,
``Plant``): our simulated musculoskeletal humanoid (its MJCF, body states, the state layout and
:class:`Humanoid`: low-level muscle control, sensors, pushes, falls) and MyoSuite's MyoLeg on its
ankle muscles (:mod:`.myoleg`, E11). Imports only config."""

from .body_state import (BodyState, check_body_state, drawn_body_states, nearest_state_index, shoe_body_state, shoe_state_name, shoe_state_names, sim_body_states)
from .humanoid import Humanoid, RobotFellError
from .layout import (LENGTH, N_CONTROL, N_MUSCLES, N_STATE, N_ZMP, ROBOT_NAME, STATE_LABELS, STATE_LAYOUT, TENSION,
                     ZMP, StateLayout)
from .mjcf import LINKS, PAD_X, build_mjcf, check_link
from .plant import Plant, PlantKind, humanoid_kind, myoleg_kind

__all__ = ["Plant", "PlantKind", "humanoid_kind", "myoleg_kind", "BodyState", "Humanoid", "RobotFellError", "StateLayout", "STATE_LAYOUT", "ROBOT_NAME", "STATE_LABELS", "N_STATE",
           "N_CONTROL", "N_MUSCLES", "N_ZMP", "ZMP", "TENSION", "LENGTH", "PAD_X", "LINKS", "build_mjcf", "check_link", "sim_body_states", "check_body_state", "drawn_body_states", "nearest_state_index",
           "shoe_body_state", "shoe_state_name", "shoe_state_names"]
