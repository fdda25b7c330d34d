"""Floor 5, the loops that drive the robot: :func:`drive` (the one robot-driving loop),
and on it data collection, online adaptation of p and push tests. Imports config, seeding,
io, robot, data and control; a model only reaches a loop inside the controller or online
adapter it is handed."""

from .adaptation import adapt_online
from .collection import collect
from .driver import drive
from .push import PushRecord, push_test

__all__ = ["drive", "collect", "adapt_online", "push_test", "PushRecord"]
