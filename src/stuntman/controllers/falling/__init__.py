"""Falling: protective falls and dives (paper 6.1.4, 6.2).

==========  ============  ====================
controller  character     file
==========  ============  ====================
``fall``    skeleton3d    ``fall_skeleton.py``
``fall``    terminator2d  ``planar.py``
``dive``    terminator2d  ``planar.py``
==========  ============  ====================

One controller name may have one implementation per character (``fall``).
"""


def __getattr__(name: str):
    """The former module ``stuntman.controllers.falling`` was ``falling/planar.py``: forward its names."""
    from stuntman.controllers._moved import forward

    return forward(__name__, name)
