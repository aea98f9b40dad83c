"""What a campaign samples (Section 8-1) and how a user changes it: its TOML definition.

What a campaign samples (Section 8-1) and how a user changes it: distributions, Beaufort
sea-state presets, and the campaign TOML file.

Every condition has a distribution: ``uniform`` (``low``, ``high``), ``normal`` (``mean``,
``std``) or ``fixed`` (``value``). A sample draws one uniform variate per condition and per
heave component, always in the same order, and maps it through the distribution's inverse
CDF, so changing one condition's distribution leaves every other draw of every sample as it
was.

Sea-state presets bound the wind at the reference altitude and each of the three heave
components' amplitude by the upper limits of a Beaufort level (WMO Beaufort scale: wind 0.2,
1.5, 3.3, 5.4 and 7.9 m/s; probable wave height 0, 0.1, 0.2, 0.6 and 1 m for levels 0..4).
Level 4 is the thesis's campaign (Section 8-1: 0..8 m/s, 0..1 m per component), the default;
levels 5 and 6 (10.7 and 13.8 m/s, 2 and 3 m) go beyond it.

The ``sea`` world sets wind, turbulence, sea and camera together from the Beaufort
level: :func:`sea_state_distributions` and :func:`sea_world_config`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import ConfigError
from ..mission.conditions import (  # noqa: F401 - the sea world, named here too
    BEAUFORT_WIND_10M,
    SEA_CAMERA_DELAY,
    SEA_CAMERA_NOISE,
    sea_world_config,
    sea_world_sensors,
)

__all__ = [
    "Distribution",
    "CONDITIONS",
    "SEA_STATES",
    "BEAUFORT_WIND_10M",
    "WORLDS",
    "sea_world_config",
    "default_distributions",
    "sea_state_distributions",
    "CampaignSpec",
    "load_campaign",
    "ESTIMATORS",
]

ESTIMATORS = ("perfect", "ekf", "camera", "deck")
KINDS = ("uniform", "normal", "fixed")
#: the largest campaign (missions) and chunk (vehicles of one batch) a definition may ask
MAX_SAMPLES, MAX_CHUNK = 10_000_000, 100_000


@dataclass(frozen=True)
class Distribution:
    """One condition's distribution.

    Parameters
    ----------
    kind : str
        ``uniform``, ``normal`` or ``fixed``.
    a, b : float
        ``low, high`` (uniform), ``mean, std`` (normal), ``value`` (fixed, ``b`` unused).
    """

    kind: str
    a: float
    b: float = 0.0

    def sample(self, u: float) -> float:
        """The value at the uniform variate ``u`` in (0, 1) (inverse CDF)."""
        if self.kind == "uniform":
            return self.a + u * (self.b - self.a)
        if self.kind == "normal":
            from scipy.special import ndtri

            return self.a + self.b * float(ndtri(u))
        return self.a

    def as_dict(self) -> dict[str, Any]:
        if self.kind == "uniform":
            return {"kind": "uniform", "low": self.a, "high": self.b}
        if self.kind == "normal":
            return {"kind": "normal", "mean": self.a, "std": self.b}
        return {"kind": "fixed", "value": self.a}


#: conditions, their units and the Section 8-1 defaults; the wave_* apply to each component
CONDITIONS: dict[str, tuple[str, Distribution]] = {
    "x0_m": ("initial North offset from the platform (m)", Distribution("uniform", -2.5, 2.5)),
    "y0_m": ("initial East offset from the platform (m)", Distribution("uniform", -2.5, 2.5)),
    "h0_m": ("initial altitude above MSL (m)", Distribution("uniform", 30.0, 31.0)),
    "wave_amp_m": ("amplitude of each heave component (m)", Distribution("uniform", 0.0, 1.0)),
    "wave_period_s": ("period of each heave component (s)", Distribution("uniform", 5.0, 15.0)),
    "wave_phase_deg": ("phase of each heave component (deg)", Distribution("uniform", 0.0, 360.0)),
    "wind_mps": ("wind speed at the reference altitude (m/s)", Distribution("uniform", 0.0, 8.0)),
    "wind_dir_deg": ("wind direction (deg)", Distribution("uniform", 0.0, 360.0)),
    "temperature_c": ("MSL temperature (C)", Distribution("uniform", 0.0, 30.0)),
    "yaw0_deg": ("initial yaw (deg; not in Section 8-1, which starts at 0)",
                 Distribution("fixed", 0.0)),
}  # fmt: skip

#: Beaufort level: (upper wind speed m/s, upper heave amplitude per component m) of the
#: thesis's world, the wind at its 100 m reference height
SEA_STATES: dict[int, tuple[float, float]] = {
    0: (0.2, 0.0),
    1: (1.5, 0.1),
    2: (3.3, 0.2),
    3: (5.4, 0.6),
    4: (8.0, 1.0),  # the thesis's bounds (7.9 m/s rounded up, Section 8-1)
    5: (10.7, 2.0),
    6: (13.8, 3.0),
}
#: the worlds a campaign flies in: the thesis's (Section 8-1), or a sea worth landing in
WORLDS = ("thesis", "sea")
def default_distributions() -> dict[str, Distribution]:
    """The Section 8-1 distributions."""
    return {k: d for k, (_, d) in CONDITIONS.items()}


def sea_state_distributions(level: int, world: str = "thesis") -> dict[str, Distribution]:
    """Section 8-1 with the wind and heave bounded by Beaufort ``level`` (0..6).

    ``thesis``: wind at 100 m from 0 to the level's upper speed, and each of the three heave
    sinusoids up to the level's amplitude. ``sea``: the wind at 10 m inside the level's WMO
    band (given at the 100 m reference through the power law, exponent 0.10), and no
    sinusoids: the sea is drawn from a spectrum set by the wind (:func:`sea_world_config`)."""
    if level not in SEA_STATES:
        raise ValueError(f"sea_state: Beaufort level must be one of {sorted(SEA_STATES)}")
    d = default_distributions()
    if world == "sea":
        lo, hi = BEAUFORT_WIND_10M[level]
        to_ref = (100.0 / 10.0) ** 0.10
        d["wind_mps"] = Distribution("uniform", lo * to_ref, hi * to_ref)
        d["wave_amp_m"] = Distribution("fixed", 0.0)
        return d
    wind, amp = SEA_STATES[level]
    d["wind_mps"] = Distribution("uniform", 0.0, wind)
    d["wave_amp_m"] = Distribution("uniform", 0.0, amp) if amp > 0 else Distribution("fixed", 0.0)
    return d


@dataclass(frozen=True)
class CampaignSpec:
    """A campaign: what to fly, on which conditions, and how often.

    Parameters
    ----------
    samples : int
        Number of sampled conditions.
    controllers : tuple of str
        Controllers compared on the same conditions.
    estimator : str
        ``perfect`` (state knowledge), ``ekf`` (the estimators in the loop), or one of two
        readings of the thesis's perfect state kept as experiments: ``camera`` (the horizontal
        position from the delayed camera fixes, :class:`~..sim.mission.PerfectWithCamera`),
        ``deck`` (the deck's true height and rate too, :class:`~..sim.mission.PerfectWithDeck`).
    seed : int
        Campaign seed.
    chunk_size : int
        Samples per chunk (one batch of the engine). A chunk's Python work per control step
        is the same whatever its size, so fewer, larger chunks are faster (1000 IBKS missions
        with the estimators, 2 workers: 45.8 s in chunks of 50, 39.2 s in chunks of 250); each
        is saved when done, so a killed campaign loses at most the chunks in flight (one of
        250 such missions is about 20 s of a worker's time on the 2-core machine).
    uncertainty : dict
        Plant uncertainty multipliers (``mass``, ``inertia``, ...).
    sea_state : int
        Beaufort preset of the wind and heave bounds, 0..6 (4: Section 8-1).
    distributions : dict
        Per-condition overrides of the preset (:data:`CONDITIONS` names).
    world : str
        ``thesis`` (Section 8-1: steady wind, three heave sinusoids) or ``sea``: the wind of
        the Beaufort level with Dryden turbulence, a JONSWAP sea of the Pierson-Moskowitz
        height and period for that wind, a rolling and pitching deck, landing-gear contact
        and camera noise (:func:`sea_world_config`).
    """

    samples: int = 200
    controllers: tuple[str, ...] = ("bks", "ibks")
    estimator: str = "perfect"
    seed: int = 0
    chunk_size: int = 250
    uncertainty: dict[str, float] = field(default_factory=dict)
    sea_state: int = 4
    distributions: dict[str, Distribution] = field(default_factory=dict)
    world: str = "thesis"

    def conditions(self) -> dict[str, Distribution]:
        """The distribution of every condition: the preset, then the overrides."""
        return {**sea_state_distributions(self.sea_state, self.world), **self.distributions}

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["controllers"] = list(self.controllers)
        d["distributions"] = {k: v.as_dict() for k, v in self.distributions.items()}
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "campaign") -> CampaignSpec:
        """Build and validate a spec; errors name ``source`` and the field."""
        return _parse(data, source)

    def __post_init__(self) -> None:
        if isinstance(self.controllers, str) or not all(
            isinstance(c, str) for c in self.controllers
        ):
            raise TypeError(
                f"controllers: must be a tuple of controller names, e.g. ('bks',), "
                f"got {self.controllers!r}"
            )

    def validate(self, source: str = "campaign") -> CampaignSpec:
        """Check every field (the same rules as the TOML file); returns self."""
        _parse(self.as_dict(), source)
        return self


def _err(source: str, key: str, rule: str) -> ConfigError:
    return ConfigError(f"{source}: {key}", rule)


def _parse_distribution(source: str, name: str, raw: Any) -> Distribution:
    key = f"distributions.{name}"
    if name not in CONDITIONS:
        raise _err(source, key, f"unknown condition (known: {', '.join(CONDITIONS)})")
    if not isinstance(raw, dict):
        raise _err(source, key, "must be a table with kind and its parameters")
    kind = raw.get("kind")
    if kind not in KINDS:
        raise _err(source, f"{key}.kind", f"must be one of {', '.join(KINDS)}")
    need = {"uniform": ("low", "high"), "normal": ("mean", "std"), "fixed": ("value",)}[kind]
    extra = set(raw) - {"kind", *need}
    if extra:
        raise _err(source, f"{key}.{sorted(extra)[0]}", f"unknown for a {kind} distribution")
    vals = []
    for p in need:
        v = raw.get(p)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise _err(source, f"{key}.{p}", "must be a finite number")
        vals.append(float(v))
    if kind == "uniform" and not vals[0] <= vals[1]:
        raise _err(source, f"{key}.high", "must not be below low")
    if kind == "normal" and vals[1] < 0:
        raise _err(source, f"{key}.std", "must not be negative")
    return Distribution(kind, *vals)


def _parse(data: dict[str, Any], source: str) -> CampaignSpec:
    from ..config import Uncertainty
    from ..control.registry import CONTROLLERS

    known = {f.name for f in dataclasses.fields(CampaignSpec)}
    for k in data:
        if k not in known:
            raise _err(source, k, f"unknown field (known: {', '.join(sorted(known))})")
    d = CampaignSpec()
    out: dict[str, Any] = {}
    for name in ("samples", "seed", "chunk_size", "sea_state"):
        v = data.get(name, getattr(d, name))
        if isinstance(v, bool) or not isinstance(v, int):
            raise _err(source, name, "must be an integer")
        out[name] = v
    if not 1 <= out["samples"] <= MAX_SAMPLES:
        raise _err(source, "samples", f"must be 1..{MAX_SAMPLES:,}")
    if not 1 <= out["chunk_size"] <= MAX_CHUNK:
        raise _err(source, "chunk_size", f"must be 1..{MAX_CHUNK:,} (one batch's vehicles)")
    if not 0 <= out["seed"] <= 2**32 - 1:
        raise _err(source, "seed", "must be in 0..4294967295")
    if out["sea_state"] not in SEA_STATES:
        raise _err(
            source, "sea_state", f"must be a Beaufort level {min(SEA_STATES)}..{max(SEA_STATES)}"
        )
    world = data.get("world", d.world)
    if world not in WORLDS:
        raise _err(source, "world", f"must be one of {', '.join(WORLDS)}")
    out["world"] = world
    ctrls = data.get("controllers", list(d.controllers))
    if isinstance(ctrls, str):
        ctrls = [c.strip() for c in ctrls.split(",") if c.strip()]
    if not isinstance(ctrls, list | tuple) or not ctrls:
        raise _err(source, "controllers", "must be a non-empty list")
    for c in ctrls:
        if c not in CONTROLLERS:
            raise _err(
                source, "controllers", f"unknown controller {c!r} (known: {', '.join(CONTROLLERS)})"
            )
    if len(set(ctrls)) != len(ctrls):
        raise _err(source, "controllers", "lists a controller twice")
    out["controllers"] = tuple(ctrls)
    est = data.get("estimator", d.estimator)
    if est not in ESTIMATORS:
        raise _err(source, "estimator", f"must be one of {', '.join(ESTIMATORS)}")
    out["estimator"] = est
    unc = data.get("uncertainty", {})
    if not isinstance(unc, dict):
        raise _err(source, "uncertainty", "must be a table of multipliers")
    names = {f.name for f in dataclasses.fields(Uncertainty)}
    for k, v in unc.items():
        if k not in names:
            raise _err(source, f"uncertainty.{k}", f"unknown (known: {', '.join(sorted(names))})")
        if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0:
            raise _err(source, f"uncertainty.{k}", "must be a positive number")
    out["uncertainty"] = {k: float(v) for k, v in unc.items()}
    dist = data.get("distributions", {})
    if not isinstance(dist, dict):
        raise _err(source, "distributions", "must be a table of condition tables")
    out["distributions"] = {
        k: v if isinstance(v, Distribution) else _parse_distribution(source, k, v)
        for k, v in dist.items()
    }
    return CampaignSpec(**out)


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read a campaign TOML file (docs/commands/montecarlo.md); errors name the file and field."""
    from ..core.files import InputFileError, read_toml

    path = Path(path)
    try:
        data = read_toml(path)
    except InputFileError as exc:
        raise ConfigError(exc.path, exc.message) from None
    return _parse(data, str(path))
