"""Sitting down on a chair and getting up from it (paper 6.1.3, 6.3, Fig. 7).

================  ============  ===============
controller        character     file
================  ============  ===============
``sit``           terminator2d  ``planar.py``
``lean-forward``  terminator2d  ``planar.py``
``rise``          terminator2d  ``planar.py``
``sit``           skeleton3d    ``skeleton.py``
``lean-forward``  skeleton3d    ``skeleton.py``
``rise``          skeleton3d    ``skeleton.py``
================  ============  ===============

``common.py`` holds the machinery both implementations share (chair geometry, conditions, the closed-loop pose
base class, the params they share); it defines no registered controller.
"""


def __getattr__(name: str):
    """The former module ``stuntman.controllers.chair`` was ``chair/planar.py``: forward its names."""
    from stuntman.controllers._moved import forward

    return forward(__name__, name)
