"""Getting up: from lying on the floor to standing (paper 6.1.5-6.1.6, Fig. 1 frames 4-9).

==========================  ==============  ===========================
controller                  character       file
==========================  ==============  ===========================
``rollover``                skeleton3d      ``rollover.py``
``prone-to-standing``       skeleton3d      ``prone_to_standing.py``
``prone-to-all-fours``      skeleton3d      ``prone_to_standing.py``
``supine-to-standing``      skeleton3d      ``supine_to_standing.py``
==========================  ==============  ===========================

``common.py`` holds what the 3D get-ups share (lying conditions, contact tests, the keyframe
state-machine base class, the two-stage rise path); it defines no controller.
"""
