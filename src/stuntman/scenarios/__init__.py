"""Named scenarios, their command scripts, and the runner."""

from stuntman.scenarios.base import Scenario
from stuntman.scenarios.registry import get, names

__all__ = ["Scenario", "get", "names"]
