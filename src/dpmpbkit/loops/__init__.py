"""Floor 5, the loops that drive the robot: :func:`drive` (the one robot-driving loop),
and on it data collection, online adaptation of p, push tests and the grid search of a PD
on push trials. Imports config, seeding, io, robot, data, control and analysis's metrics; a model only reaches a loop inside the controller or online
adapter it is handed."""

from .adaptation import adapt_online, online_end_points
from .collection import collect
from .driver import drive
from .push import PushRecord, choose_candidate, push_test, trial_seeds, tune_pd

__all__ = ["drive", "collect", "adapt_online", "online_end_points", "push_test", "PushRecord", "trial_seeds", "tune_pd",
           "choose_candidate"]
