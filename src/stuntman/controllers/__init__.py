"""The controller repertoire, grouped by skill family, and the registry.

=============  ==========================================================================================
folder         controllers
=============  ==========================================================================================
``standing/``  ``balance``, ``stand``, ``default``
``stepping/``  ``stand-to-step``, ``step-forward``, ``step-back``, ``step-to-stand``, ``protective-step``
``falling/``   ``fall``, ``dive``
``getup/``     ``rollover``, ``prone-to-standing``, ``prone-to-all-fours``, ``supine-to-standing``,
               ``kneel``, ``kneel-to-stand``, ``kneel-to-stand-lunge``, ``kneel-from-back``
``chair/``     ``sit``, ``lean-forward``, ``rise``
``gait/``      ``walk``
``stunts/``    ``kip``, ``plunge-and-roll``, ``tackle``
``learned/``   ``policy-balance``
=============  ==========================================================================================

Each family's ``__init__`` has the table controller -> file (``stuntman describe NAME`` prints it too);
``registry.py`` finds them all; ``params/<name>.json`` holds tuned parameter sets. The modules' former flat
names (``stuntman.controllers.balance``, ...) stay importable (``_moved``).
"""

from stuntman.controllers import _moved

_moved.install()

from stuntman.controllers.registry import make, names
from stuntman.controllers.standing.balance import Balance
from stuntman.controllers.standing.default import Default

__all__ = ["Balance", "Default", "make", "names"]
