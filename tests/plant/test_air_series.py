"""The air's series (density and wind carried from an RK4 step's first stage to its later
ones) against the power laws they stand for, Eqs. 3-51 and 3-54."""

from __future__ import annotations

import numpy as np
import pytest

from buoyland.config import Config
from buoyland.plant.environment import (
    DENSITY_SERIES_RANGE,
    WIND_SERIES_RANGE,
    density_at,
    density_series,
    wind_ned,
    wind_series,
)
from buoyland.plant.layout import (
    P_G0,
    P_LAPSE,
    P_RGAS,
    P_TMSL,
    P_WIND_HMIN,
    P_WIND_P,
    P_WIND_V,
)
from buoyland.plant.params import pack_plant_params

#: a few units in the last place: the series' left-out terms are below 1e-19 of the value
#: within their ranges, so what is left is the rounding of a dozen products and sums, and
#: of the power law itself (3.3 ulps at worst on a dense grid of these heights)
ULPS = 8 * np.finfo(float).eps


def _row(exponent: float = 0.143, speed: float = 5.0) -> np.ndarray:
    p = pack_plant_params(Config())[0]
    p[P_WIND_V], p[P_WIND_P] = speed, exponent
    return p


@pytest.mark.parametrize("exponent", [0.1, 0.143, 0.5, 1.0])
def test_the_wind_series_is_the_power_law_to_rounding_within_its_range(exponent) -> None:
    p = _row(exponent)
    for h0 in (p[P_WIND_HMIN], 0.7, 1.0, 3.0, 10.0, 80.0):
        wn0, we0 = wind_ned(h0, p)
        h0c = max(h0, p[P_WIND_HMIN])
        for d in np.linspace(-0.999 * WIND_SERIES_RANGE, 0.999 * WIND_SERIES_RANGE, 41):
            h = h0c * (1.0 + d)
            wn, we, ok = wind_series(h, h0, wn0, we0, p[P_WIND_HMIN], exponent)
            if h < p[P_WIND_HMIN]:
                continue  # clipped: not a change of the law's height
            rn, re = wind_ned(h, p)
            assert ok
            assert abs(wn - rn) <= ULPS * abs(rn) and abs(we - re) <= ULPS * abs(re)


def test_the_wind_series_hands_back_what_it_cannot_take() -> None:
    p = _row(0.143)
    wn0, we0 = wind_ned(2.0, p)
    hmin = p[P_WIND_HMIN]
    assert not wind_series(2.0 * (1.0 + 2.0 * WIND_SERIES_RANGE), 2.0, wn0, we0, hmin, 0.143)[2]
    assert not wind_series(2.0 * 1.001, 2.0, wn0, we0, hmin, 1.5)[2]  # exponent above 1
    # no wind: nothing to carry at any height, even from the sea's surface
    assert wind_series(50.0, -1.0, 0.0, 0.0, 0.0, 0.143) == (0.0, 0.0, True)


def test_the_density_series_is_the_power_law_to_rounding_within_its_range() -> None:
    p = pack_plant_params(Config())[0]
    args = p[P_TMSL], p[P_LAPSE], p[P_RGAS], p[P_G0]
    for h0 in (-2.0, 0.0, 1.0, 10.0, 100.0, 1000.0):
        rho0 = density_at(h0, p)
        # the base's relative change is lapse (h - h0) / T(h0): the heights it allows
        span = DENSITY_SERIES_RANGE * (p[P_TMSL] + p[P_LAPSE] * h0) / abs(p[P_LAPSE])
        for dh in np.linspace(-0.999 * span, 0.999 * span, 41):
            rho, ok = density_series(h0 + dh, h0, rho0, *args)
            ref = density_at(h0 + dh, p)
            assert ok
            assert abs(rho - ref) <= ULPS * ref
        assert not density_series(h0 + 2.0 * span, h0, rho0, *args)[1]
