"""``stand``: a composite controller (paper 3.1) = balance + protective stepping, usable as one controller.

Description
    Groups the standing skills into one encapsulated controller: ``balance`` while the ankle strategy
    suffices, ``stand-to-step`` (2D) when a push needs a step, ``step-to-stand`` to bring the feet back
    together, then ``balance`` again. The composite arbitrates among its children exactly as the supervisor
    does; child transitions are logged as ``stand/<child>``.

Pre-conditions
    Any child's pre-conditions hold (its score is the best child's, capped at the composite's weight).

Post-conditions
    Sustaining: the composite succeeds when its active child succeeds and no other child scores higher
    (standing balanced: balance's Appendix A post-conditions).

Expected performance (failure test)
    Fails when the active child fails and no other child can take over (e.g. a push beyond a step's reach).

Parameters
    None of its own: its tunables are its children's (each loads its own params). ``CHILDREN`` (the
    child controllers per character kind) is its structure, not a tunable.

Source
    Paper section 3.1 ("we may wish to group ... controllers together into a cluster that can be treated as
    one encapsulated controller").
"""

from __future__ import annotations

from stuntman.control.composite import CompositeController

CHILDREN = {"terminator2d": ("balance", "stand-to-step", "step-to-stand")}  # child controllers per kind


class Stand(CompositeController):
    __doc__ = __doc__
    name = "stand"
    characters = tuple(CHILDREN)
    weight = 15  # as balance's: the composite guarantees "stay standing" while a child applies

    def __init__(self, info):
        from stuntman.controllers import registry

        children = [registry.make(n, info) for n in CHILDREN[info.kind]]
        super().__init__(info, "stand", children, weight=Stand.weight)
