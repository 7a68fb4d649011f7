"""Learned-policy files, under their former name: the format belongs to the learned-policy controllers and
now lives in ``stuntman.controllers.learned.policy_file``. Kept so that
``from stuntman.learn.policyfile import ...`` keeps working."""

from stuntman.controllers.learned.policy_file import (ACTION_SPEC, ACTION_SPEC_VERSION, FORMAT,
                                                      GAIN_TABLES, INPUT_NAME, OBSERVATION_SPEC, OUTPUT_NAME,
                                                      POSES, PDOffsetAction, Policy, PolicyFileError, action_spec,
                                                      gain_table, load_policy, load_policy_bytes, metadata_block,
                                                      observation_spec, policy_sha256, read_metadata)

__all__ = ["ACTION_SPEC", "ACTION_SPEC_VERSION", "FORMAT", "GAIN_TABLES", "INPUT_NAME", "OBSERVATION_SPEC", "OUTPUT_NAME", "POSES", "PDOffsetAction", "Policy", "PolicyFileError", "action_spec", "gain_table", "load_policy", "load_policy_bytes", "metadata_block", "observation_spec", "policy_sha256", "read_metadata"]
