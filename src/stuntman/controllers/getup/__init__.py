"""Getting up: from lying on the floor to kneeling or standing (paper 6.1.5-6.1.6, Table 1, Fig. 1
frames 4-9, Fig. 4).

========================  ============  =========================
controller                character     file
========================  ============  =========================
``rollover``              skeleton3d    ``rollover.py``
``prone-to-standing``     skeleton3d    ``prone_to_standing.py``
``prone-to-all-fours``    skeleton3d    ``prone_to_standing.py``
``supine-to-standing``    skeleton3d    ``supine_to_standing.py``
``kneel``                 skeleton3d    ``kneel_skeleton.py``
``kneel``                 terminator2d  ``kneeling.py``
``kneel-to-stand``        terminator2d  ``kneeling.py``
``kneel-to-stand-lunge``  terminator2d  ``kneeling.py``
``kneel-from-back``       terminator2d  ``kneel_from_back.py``
========================  ============  =========================

``common.py`` holds what the get-ups share (lying conditions, contact tests, the keyframe state-machine base
class, the two-stage rise path, the support-hull margin of chosen contacts); it defines no controller.
"""
