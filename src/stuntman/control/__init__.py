"""The control framework: the controller contract, conditions, the supervisor, composites, commands."""

from stuntman.control.composite import CompositeController
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, gain_vectors
from stuntman.control.supervisor import Supervisor

__all__ = ["Command", "CompositeController", "Condition", "Controller", "GainRow", "Goal", "Supervisor",
           "gain_vectors"]
