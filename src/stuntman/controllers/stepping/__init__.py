"""Stepping: protective and commanded steps (paper 6.1.2, Table 1).

===================  ============  ======================
controller           character     file
===================  ============  ======================
``stand-to-step``    terminator2d  ``planar.py``
``step-forward``     terminator2d  ``planar.py``
``step-back``        terminator2d  ``planar.py``
``step-to-stand``    terminator2d  ``planar.py``
``protective-step``  skeleton3d    ``protective_step.py``
===================  ============  ======================
"""


def __getattr__(name: str):
    """The former module ``stuntman.controllers.stepping`` was ``stepping/planar.py``: forward its names."""
    from stuntman.controllers._moved import forward

    return forward(__name__, name)
