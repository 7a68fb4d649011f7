"""stuntman: composable controllers for physics-based character animation on MuJoCo.

Faloutsos, van de Panne and Terzopoulos, "Composable Controllers for Physics-Based Character
Animation", SIGGRAPH 2001. Public API::

    import stuntman
    r = stuntman.run("stand-3d", seed=0, out="runs/demo", video=True)
    r.summary["characters"]["c0"]["sequence"]
    # ['balance', 'fall', 'default', 'rollover', 'prone-to-standing', 'balance']

Subpackages: ``characters`` (models), ``sim`` (world, sensors, audit, record), ``control`` (contract,
supervisor), ``controllers`` (repertoire), ``scenarios``, ``render``, ``envs`` (Gymnasium environments,
registered on import: ``gymnasium.make("stuntman/Balance2D-v0")``).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must precede the first mujoco import

from stuntman.scenarios.runner import Run, run  # noqa: E402
from stuntman import envs as _envs  # noqa: E402,F401 - registers the Gymnasium environments (stuntman/<Name>-v0)

__version__ = "0.1.0"
__all__ = ["Run", "run", "__version__"]
