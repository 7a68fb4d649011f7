"""Gymnasium environments of stuntman's skills, registered as ``stuntman/<Name>-v0`` on import.

================================  ==============  ================================================
id                                character       skill (the hand-written controller it mirrors)
================================  ==============  ================================================
``stuntman/Balance2D-v0``         terminator2d    balance under pushes (``balance``)
``stuntman/Balance3D-v0``         skeleton3d      balance under pushes (``balance``)
``stuntman/ProneToStanding3D-v0`` skeleton3d      getting up from prone (``prone-to-standing``)
================================  ==============  ================================================

``import stuntman`` (or ``import stuntman.envs``) registers them; then ``gymnasium.make(id, **kwargs)``
passes ``bounds`` (``PerturbationBounds``), ``pushes`` (``PushProcess``, balance only) and ``episode_s`` to
the class. Each class docstring documents observation, action, reward, termination and truncation; see also
docs/policies.md.
"""

from __future__ import annotations

ENVS = {
    "stuntman/Balance2D-v0": "stuntman.envs.balance:Balance2DEnv",
    "stuntman/Balance3D-v0": "stuntman.envs.balance:Balance3DEnv",
    "stuntman/ProneToStanding3D-v0": "stuntman.envs.getup:ProneToStanding3DEnv",
}


def register() -> None:
    """Register every environment with Gymnasium (idempotent)."""
    import gymnasium

    for env_id, entry in ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry, disable_env_checker=False)


register()
