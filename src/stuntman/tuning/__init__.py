"""Tuning controllers as a product feature: CMA-ES (the ``cma`` package) over a declared tuning spec.

    from stuntman import tuning
    spec = tuning.load_spec("balance-2d").with_overrides(generations=3)
    result = tuning.tune(spec, out="balance.json", workers=4)

Over a distribution of bodies and floors (``stuntman tune ... --vary``): ``spec.with_vary(
tuning.BodyFloorDistribution(height_range_m=(1.6, 1.9)))`` draws one per episode; ``spec.with_body(
height_m=1.6, friction=0.8)`` fixes one (``stuntman.tuning.spec``: a spec's ``distribution.vary`` and
``distribution.body``).

``stuntman tune CONTROLLER --spec NAME`` is the same from the command line. Specs are data
(``stuntman/tuning/specs/<name>.json``, ``stuntman.tuning.spec``); the search, its objective and its
checkpoints are described in ``stuntman.tuning.search``; the result is a params file with provenance
(``stuntman.control.params``).
"""

from stuntman.learn.variation import BodyFloorDistribution
from stuntman.tuning.search import Candidate, TuneResult, candidate_params, tune
from stuntman.tuning.spec import SpecError, TuningSpec, get_path, set_path, specs_for
from stuntman.tuning.spec import load as load_spec
from stuntman.tuning.spec import names as spec_names

__all__ = ["BodyFloorDistribution", "Candidate", "SpecError", "TuneResult", "TuningSpec", "candidate_params",
           "get_path", "load_spec", "set_path", "spec_names", "specs_for", "tune"]
