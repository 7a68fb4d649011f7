"""Learned policies: controllers whose action comes from a trained network (ONNX) rather than a hand-written law.

==================  ============  =====================
controller          character     file
==================  ============  =====================
``policy-balance``  terminator2d  ``policy_balance.py``
==================  ============  =====================

``policy_file.py`` is the policy-file format (ONNX with a metadata block, the observation and action specs);
``stuntman.learn.policyfile`` re-exports it under its former name. ``observation.py`` is the observation
policies see (the learned features in body-relative units, spec ``stuntman-relative-features`` version 1).
"""
