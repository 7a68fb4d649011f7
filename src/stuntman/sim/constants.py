"""The physical constants and the timing of the control loop, defined once; every other module imports them.

* ``GRAVITY`` (m/s^2): the magnitude of the world's gravity. The model keeps MuJoCo's default gravity
  vector (0, 0, -9.81), which ``World`` does not change; a test checks that ``model.opt.gravity`` equals
  ``(0, 0, -GRAVITY)``. Controllers use it for body weight (``mass_kg * GRAVITY``) and for the
  inverted-pendulum frequency of the capture point (``sqrt(GRAVITY / com_height)``).
* ``TIMESTEP_S``: the physics step (500 Hz); the PD servos run at this rate inside ``mj_step``.
* ``CONTROL_DT_S``: the control tick (50 Hz): sensors, supervisor and controllers run once per tick
  (``stuntman.sim.loop``); controllers that integrate rates advance them by this per ``step()``.
* ``RECORD_DT_S``: the trajectory sample interval of a scenario's record (100 Hz, two per tick).
* ``PHYSICS_STEPS_PER_TICK``, ``STEPS_PER_RECORD``, ``RECORDS_PER_TICK``: the same timing in whole steps.
"""

from __future__ import annotations

GRAVITY = 9.81  # m/s^2, MuJoCo's default |gravity| (the model's opt.gravity is (0, 0, -GRAVITY))
TIMESTEP_S = 0.002  # physics step (s)
CONTROL_DT_S = 0.02  # control tick (s): supervisor + controllers at 50 Hz
RECORD_DT_S = 0.01  # trajectory samples at 100 Hz (two per control tick)
PHYSICS_STEPS_PER_TICK = int(round(CONTROL_DT_S / TIMESTEP_S))  # 10
STEPS_PER_RECORD = int(round(RECORD_DT_S / TIMESTEP_S))  # 5
RECORDS_PER_TICK = int(round(CONTROL_DT_S / RECORD_DT_S))  # 2
