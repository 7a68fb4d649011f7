"""The learned-feature vector, under its former name: it is computed from the sensors and now lives in
``stuntman.sim.features`` (where the controllers' learned policies can use it without importing ``learn``).
Kept so that ``from stuntman.learn.features import ...`` keeps working."""

from stuntman.sim.features import (BODY_FLOOR_FEATURES, FEATURE_SPEC_VERSION, MARGIN_CLIP_M,
                                   OBSERVATION_FEATURE_SPECS, feature_names, features, observation,
                                   observation_names, spec_mismatch_message)

__all__ = ["BODY_FLOOR_FEATURES", "FEATURE_SPEC_VERSION", "MARGIN_CLIP_M", "OBSERVATION_FEATURE_SPECS", "feature_names", "features", "observation", "observation_names", "spec_mismatch_message"]
