"""Every committed tuning spec fits its controller: it loads (each field a real float of the params dataclass,
so no dimension of a search silently does nothing) and starts inside its own bounds (the start point is the
controller's params; a value outside a field's bounds would be clipped, so the search would not start there)."""

from __future__ import annotations

import pytest

from stuntman.controllers import registry as creg
from stuntman.tuning import spec as S


@pytest.mark.parametrize("name", S.names())
def test_spec_loads_and_the_params_lie_inside_its_bounds(name):
    sp = S.load(name)  # raises SpecError on an unknown or non-float field
    base = creg.get_class(sp.controller, sp.character).default_params()
    assert len({f.path for f in sp.fields}) == len(sp.fields)
    for f in sp.fields:
        v = S.get_path(base, f.path)
        assert f.lo <= v <= f.hi, f"{name}: {f.path} = {v} outside [{f.lo}, {f.hi}]"
