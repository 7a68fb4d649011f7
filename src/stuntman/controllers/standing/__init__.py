"""Standing: balancing on two feet and the fallback that holds any posture (paper 6.1.1, Appendix A).

===========  ============  ==============
controller   character     file
===========  ============  ==============
``balance``  both          ``balance.py``
``stand``    terminator2d  ``stand.py``
``default``  both          ``default.py``
===========  ============  ==============

``stand`` is a composite (paper 3.1) of ``balance`` and the planar stepping controllers (``stepping/``).
"""
