"""params.yaml -> typed, validated dataclasses. The one place config is read (floor 1).

Every stage, notebook and CLI call goes through :func:`load_params`. An unknown key, a
value of the wrong type, or an impossible value stops with :class:`ConfigError` naming
the key (``collect.theta_min_rad``), before anything is simulated or written.

Units follow the paper: a key ending in ``_deg`` is in degrees, ``_rad`` in radians, and
the code converts to SI at the point of use.
"""

from .designs import design_settings
from .myoleg import MyoLegBodyChangeParams, MyoLegParams, MyoLegSettleParams, MyoLegStanceParams, MyoLegStudyParams
from .params import Params
from .loading import load_params, params_from_dict, read_params_dict, replace_checked
from .rates import RateSetting, rate_online, rate_setting
from .sections import (COLLECTION_METHODS, GENERALISATION_EXECUTORS, CollectParams, ConfigError, ControlParams, ControlRateParams, DesignParams, DrawnStatesParams,
                       GeneralisationParams, ModelParams, NoiseParams, OnlineParams, PushParams, RenderParams,
                       RobotParams,
                       ShoeExperimentParams, ShoeParams, TrainParams, TrainRunParams)

__all__ = ["load_params", "params_from_dict", "read_params_dict", "replace_checked", "ConfigError", "COLLECTION_METHODS", "Params", "RobotParams",
           "NoiseParams", "ShoeParams", "CollectParams", "ModelParams", "TrainParams", "TrainRunParams",
           "OnlineParams", "ControlParams", "PushParams", "ShoeExperimentParams", "DrawnStatesParams", "DesignParams",
           "GeneralisationParams", "GENERALISATION_EXECUTORS", "RenderParams", "ControlRateParams", "RateSetting", "rate_online", "rate_setting",
           "design_settings", "MyoLegParams", "MyoLegSettleParams", "MyoLegStanceParams", "MyoLegStudyParams",
           "MyoLegBodyChangeParams"]
