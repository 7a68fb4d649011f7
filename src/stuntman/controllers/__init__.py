"""The controller repertoire, one file per controller, and the registry."""

from stuntman.controllers.balance import Balance
from stuntman.controllers.default import Default
from stuntman.controllers.registry import make, names

__all__ = ["Balance", "Default", "make", "names"]
