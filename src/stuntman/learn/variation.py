"""The distribution of bodies and floors that controllers must work across (issue 14), as data.

``BodyFloorDistribution`` holds the ranges: height ``height_range_m`` (m), body-mass index ``bmi_range``
(kg/m^2), ``sexes`` (de Leva's segment tables, ``characters.anthropometry.SEXES``) and floor friction
``friction_range``. The defaults are the issue's: 1.55-1.95 m, BMI 18.5-30, both sexes, friction 0.6-1.2.
``validate()`` checks them against what the body and the floor accept (``characters.body.HEIGHT_RANGE_M``,
``BMI_RANGE``, ``sim.world.FRICTION_RANGE``) and raises ``ValueError`` with a one-line message naming the
valid range.

Sampling (``sample(rng)``): height, BMI and friction uniform in their ranges, sex uniform over ``sexes``;
the mass follows from height and BMI (so every drawn body is inside the BMI range by construction).
Reproducibility per episode: ``body_stream(ss)`` derives the body's own ``SeedSequence`` from an
episode's sequence (same entropy, the spawn key extended by ``BODY_STREAM_KEY``), so the body drawn for
episode ``i`` depends only on the episode's seed, and the episode's perturbation draws (made from ``ss``
itself) are the same with and without variation.

A distribution file (``--vary-spec``) is JSON with any of the keys ``height_range_m``, ``bmi_range``,
``sexes``, ``friction_range`` (missing keys keep their defaults).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from stuntman.characters import anthropometry as anth
from stuntman.characters import body as body_mod
from stuntman.sim.world import FRICTION_RANGE

DEFAULT_HEIGHT_RANGE_M = (1.55, 1.95)
DEFAULT_BMI_RANGE = (18.5, 30.0)
DEFAULT_FRICTION_RANGE = (0.6, 1.2)
BODY_STREAM_KEY = 0xB0D1  # spawn-key word of the body stream (far above any episode's own spawn count)
SPEC_KEYS = ("height_range_m", "bmi_range", "sexes", "friction_range")


@dataclasses.dataclass(frozen=True)
class BodyFloor:
    """One drawn body and floor."""

    height_m: float
    mass_kg: float
    sex: str
    friction: float

    @property
    def bmi(self) -> float:
        return body_mod.bmi(self.height_m, self.mass_kg)

    def character_kwargs(self) -> dict:
        """``CharacterConfig`` keywords of the body."""
        return {"height_m": self.height_m, "mass_kg": self.mass_kg, "sex": self.sex}


@dataclasses.dataclass(frozen=True)
class BodyFloorDistribution:
    height_range_m: tuple[float, float] = DEFAULT_HEIGHT_RANGE_M
    bmi_range: tuple[float, float] = DEFAULT_BMI_RANGE
    sexes: tuple[str, ...] = tuple(anth.SEXES)
    friction_range: tuple[float, float] = DEFAULT_FRICTION_RANGE

    def validate(self) -> "BodyFloorDistribution":
        """Return self, or raise ``ValueError`` (one line naming the valid range) on a bad range."""
        for label, rng, valid in (("height range", self.height_range_m, body_mod.HEIGHT_RANGE_M),
                                  ("BMI range", self.bmi_range, body_mod.BMI_RANGE),
                                  ("friction range", self.friction_range, FRICTION_RANGE)):
            lo, hi = rng
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(f"{label} {lo:g}-{hi:g} is empty or not finite; give LO-HI with LO <= HI")
            if lo < valid[0] or hi > valid[1]:
                raise ValueError(f"{label} {lo:g}-{hi:g} is outside the valid range {valid[0]:g}-{valid[1]:g}")
        if not self.sexes:
            raise ValueError(f"no sexes given; valid: {', '.join(anth.SEXES)}")
        bad = [s for s in self.sexes if s not in anth.SEXES]
        if bad:
            raise ValueError(f"unknown sex {bad[0]!r}; valid: {', '.join(anth.SEXES)}")
        return self

    def sample(self, rng: np.random.Generator) -> BodyFloor:
        """One body and floor drawn from ``rng`` (see the module docstring)."""
        h = float(rng.uniform(*self.height_range_m))
        b = float(rng.uniform(*self.bmi_range))
        sex = self.sexes[int(rng.integers(len(self.sexes)))]
        mu = float(rng.uniform(*self.friction_range))
        return BodyFloor(h, b * h * h, sex, mu)

    def sample_for(self, ss: np.random.SeedSequence) -> BodyFloor:
        """The body and floor of the episode whose seed sequence is ``ss``."""
        return self.sample(np.random.default_rng(body_stream(ss)))

    def describe(self) -> str:
        """One line for table headers."""
        h, b, f = self.height_range_m, self.bmi_range, self.friction_range
        return (f"height {h[0]:.2f}-{h[1]:.2f} m, BMI {b[0]:g}-{b[1]:g}, sex {'/'.join(self.sexes)}, "
                f"floor friction {f[0]:g}-{f[1]:g} (uniform)")

    def as_dict(self) -> dict:
        return {"height_range_m": list(self.height_range_m), "bmi_range": list(self.bmi_range),
                "sexes": list(self.sexes), "friction_range": list(self.friction_range)}

    @classmethod
    def from_dict(cls, d: dict) -> "BodyFloorDistribution":
        """From ``as_dict``'s form (missing keys: defaults); ``ValueError`` on unknown keys or bad values."""
        if not isinstance(d, dict):
            raise ValueError("a body-and-floor distribution must be a JSON object")
        unknown = sorted(set(d) - set(SPEC_KEYS))
        if unknown:
            raise ValueError(f"unknown distribution key {unknown[0]!r}; valid: {', '.join(SPEC_KEYS)}")
        kw = {}
        try:
            for k in ("height_range_m", "bmi_range", "friction_range"):
                if k in d:
                    lo, hi = (float(v) for v in d[k])
                    kw[k] = (lo, hi)
        except (TypeError, ValueError):
            raise ValueError(f"distribution key {k!r} must be a pair [LO, HI] of numbers") from None
        if "sexes" in d:
            if isinstance(d["sexes"], str) or not isinstance(d["sexes"], (list, tuple)):
                raise ValueError("distribution key 'sexes' must be a list of names")
            kw["sexes"] = tuple(str(s) for s in d["sexes"])
        return cls(**kw).validate()

    @classmethod
    def from_file(cls, path: str | Path) -> "BodyFloorDistribution":
        path = Path(path)
        try:
            d = json.loads(path.read_text())
        except OSError as e:
            raise ValueError(f"cannot read distribution file {str(path)!r}: {e.strerror}") from None
        except json.JSONDecodeError as e:
            raise ValueError(f"distribution file {path} is not valid JSON: {e}") from None
        return cls.from_dict(d)


def body_stream(ss: np.random.SeedSequence) -> np.random.SeedSequence:
    """The body-and-floor stream of an episode's seed sequence (independent of its own draws)."""
    return np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, BODY_STREAM_KEY))


def parse_range(text: str, label: str) -> tuple[float, float]:
    """``"LO-HI"`` or ``"LO,HI"`` as two floats; ``ValueError`` naming the form otherwise."""
    parts = text.replace(",", "-").split("-") if text else []
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"{label} {text!r} is not of the form LO-HI (e.g. 1.55-1.95)") from None


def parse_sexes(text: str) -> tuple[str, ...]:
    return tuple(s.strip() for s in text.split(",") if s.strip())
