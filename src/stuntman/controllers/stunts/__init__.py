"""Stunts: the kip-up, the plunge-and-roll dive and the tackle (paper 6.2, Figs. 9-10).

===================  ==========  ======================
controller           character   file
===================  ==========  ======================
``kip``              skeleton3d  ``kip.py``
``plunge-and-roll``  skeleton3d  ``plunge_and_roll.py``
``tackle``           skeleton3d  ``tackle.py``
===================  ==========  ======================
"""
