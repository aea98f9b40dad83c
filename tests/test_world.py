"""The world beyond the thesis (issue 14): Dryden turbulence and wave spectra, each against
its defining formula."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.signal import welch

from buoyland.config import Config, ConfigError, Sea, Turbulence, from_dict
from buoyland.plant.dynamics import derivative
from buoyland.plant.environment import density_at, hover_state, platform_height
from buoyland.plant.layout import (
    NX,
    P_GUST,
    P_INFLOW,
    P_MASS,
    P_NOISE_ID,
    P_NOISE_SEED,
    P_NWAVES,
    P_R,
    P_TURB,
    pack_plant_params,
)
from buoyland.plant.sea import pm_sea, sea_components, significant_height, spectrum
from buoyland.plant.turbulence import (
    INTENSITY_W20,
    NT,
    dryden_psd,
    dryden_scales,
    gust_step,
    inflow_factor,
)


def _turbulent_config(wind_at_10m: float, height: float = 10.0) -> Config:
    cfg = Config()
    env = cfg.environment
    # the wind blows from the South (toward North): the gust's North axis is the along-wind u
    wind = dataclasses.replace(
        env.wind, speed_ref=wind_at_10m / (height / 100.0) ** 0.10, direction_deg=180.0
    )
    turb = Turbulence(model="dryden")
    env = dataclasses.replace(env, wind=wind, turbulence=turb)
    return dataclasses.replace(cfg, environment=env)


def _gust_record(cfg: Config, height: float, n: int, steps: int, dt: float = 0.01) -> np.ndarray:
    """(steps, n, 6) gusts of ``n`` vehicles held at rest at ``height``."""
    params = pack_plant_params(cfg, n)
    params[:, P_NOISE_SEED] = 11
    params[:, P_NOISE_ID] = np.arange(n)
    x = np.tile(hover_state(cfg, 0.0, 0.0, height), (n, 1))
    state = np.zeros((n, NT))
    out = np.empty((steps, n, 6))
    for k in range(steps):
        gust_step(x, params, state, k, dt)
        out[k] = params[:, P_GUST : P_GUST + 6]
    return out


@pytest.fixture(scope="module")
def dryden_run() -> tuple[np.ndarray, dict[str, float]]:
    height, wind = 10.0, 8.0
    cfg = _turbulent_config(wind, height)
    rec = _gust_record(cfg, height, n=100, steps=20000)
    w20 = cfg.environment.wind.speed_ref * (6.096 / 100.0) ** 0.10
    sig_u, sig_w, len_u, len_w = dryden_scales(height, w20)
    return rec, {"sig_u": sig_u, "sig_w": sig_w, "L_u": len_u, "L_w": len_w, "V": wind}


def test_dryden_scales_follow_mil_f_8785c() -> None:
    # h = 50 ft: L_w = 50 ft, L_u = 50 / (0.177 + 0.000823 * 50)^1.2 ft; sigma_w = 0.1 W20
    sig_u, sig_w, len_u, len_w = dryden_scales(50 * 0.3048, 10.0)
    k = 0.177 + 0.000823 * 50
    assert sig_w == pytest.approx(1.0)
    assert sig_u == pytest.approx(1.0 / k**0.4)
    assert len_w == pytest.approx(50 * 0.3048)
    assert len_u == pytest.approx(50 / k**1.2 * 0.3048)
    # below 10 ft the model holds its 10 ft values
    assert dryden_scales(1.0, 10.0) == dryden_scales(10 * 0.3048, 10.0)
    assert INTENSITY_W20["moderate"] == pytest.approx(30 * 0.514444)


def test_dryden_variances_within_10_percent(dryden_run) -> None:
    """Each linear component's variance over 100 vehicles x 200 s against sigma^2 of the
    model (the estimate's standard error is about 3 % for L_u / V = 8 s: 2T/R per vehicle)."""
    rec, s = dryden_run
    settle = 2000  # the filters start at zero: 20 s, over twice the longest time constant
    u, v, w = rec[settle:, :, 0], rec[settle:, :, 1], rec[settle:, :, 2]
    assert np.var(u) == pytest.approx(s["sig_u"] ** 2, rel=0.10)
    assert np.var(v) == pytest.approx(s["sig_u"] ** 2, rel=0.10)
    assert np.var(w) == pytest.approx(s["sig_w"] ** 2, rel=0.10)
    p = rec[settle:, :, 3]
    b = 2 * Config().vehicle.arm_length
    om = np.linspace(0, 2000, 400001)
    var_p = np.trapezoid(dryden_psd("p", om, s["sig_w"], s["L_w"], s["V"], b), om)
    assert np.var(p) == pytest.approx(var_p, rel=0.10)


@pytest.mark.parametrize("comp, col", [("u", 0), ("v", 1), ("w", 2)])
def test_dryden_spectra_within_10_percent(dryden_run, comp: str, col: int) -> None:
    """Welch spectra of the samples, averaged over 100 vehicles, against the MIL-F-8785C
    forms in four bands from 0.1 to 5 rad/s (well below the 314 rad/s Nyquist frequency of the
    100 Hz step, where the held samples alias nothing measurable)."""
    rec, s = dryden_run
    sigma = s["sig_w"] if comp == "w" else s["sig_u"]
    length = s["L_w"] if comp == "w" else s["L_u"]
    f, pxx = welch(rec[2000:, :, col], fs=100.0, nperseg=8192, axis=0)
    om = 2 * math.pi * f
    measured = pxx.mean(axis=1) / (2 * math.pi)  # per Hz -> per rad/s, one-sided
    model = dryden_psd(comp, om, sigma, length, s["V"])
    for lo, hi in ((0.1, 0.3), (0.3, 1.0), (1.0, 2.5), (2.5, 5.0)):
        band = (om >= lo) & (om < hi)
        ratio = measured[band].sum() / model[band].sum()
        assert ratio == pytest.approx(1.0, abs=0.10), (comp, lo, hi, ratio)


def test_turbulence_streams_do_not_depend_on_the_batch() -> None:
    cfg = _turbulent_config(5.0)
    a = _gust_record(cfg, 10.0, n=6, steps=300)
    b = _gust_record(cfg, 10.0, n=3, steps=300)
    np.testing.assert_array_equal(a[:, :3], b)


def test_a_vertical_gust_changes_thrust_by_the_blade_element_sensitivity() -> None:
    """dT/dw = (dC_T/dlambda_c) rho A Omega R per rotor (Leishman Sections 3-3/3-4): with
    sigma a = 0.57 and the thesis's C_T = 0.08 (lambda_h = 0.2), -0.093 N per m/s at hover.
    A downward gust lowers the thrust, so the vehicle accelerates down."""
    cfg = _turbulent_config(0.0)
    p = pack_plant_params(cfg)[0]
    x = hover_state(cfg, 0.0, 0.0, 20.0)
    base, gusty = np.zeros(NX), np.zeros(NX)
    u_m = np.zeros(4)
    derivative(x, u_m, p, 0.0, base)
    p[P_GUST + 2] = 1.0  # 1 m/s down
    derivative(x, u_m, p, 0.0, gusty)
    factor = inflow_factor(0.1, 5.7, 0.08, 0.1)
    assert factor / 0.1 == pytest.approx(-(0.57 / 4) / (1 + 0.57 / (16 * 0.2)))
    omega = x[12]
    rho = density_at(20.0, p)
    dthrust_per_rotor = -(gusty[5] - base[5]) * p[P_MASS] / 4
    # the structural drag of the 1 m/s airflow pulls down too, far less (C_D A_D = 1.25e-3 m^2)
    drag_per_rotor = 0.5 * 1.25e-3 * rho / 4
    expect = p[P_INFLOW] * rho * math.pi * p[P_R] ** 2 * omega
    assert dthrust_per_rotor == pytest.approx(expect - drag_per_rotor, rel=1e-6)
    assert expect == pytest.approx(-0.093, abs=0.001)
    # an angular gust rolls the vehicle: rotors at +y see p_g * y of extra downward air
    p[P_GUST + 2] = 0.0
    p[P_GUST + 3] = 1.0  # p about the along-wind axis, here North (wind from the South)
    derivative(x, u_m, p, 0.0, gusty)
    assert gusty[9] > 0.0  # less thrust on the right-hand (+y) rotor: a positive roll moment


def test_every_new_option_off_leaves_the_plant_row_of_the_thesis() -> None:
    p = pack_plant_params(Config())[0]
    assert p[P_TURB] == 0.0 and not p[P_GUST : P_GUST + 6].any() and p[P_INFLOW] == 0.0
    assert p[P_NWAVES] == 0


def test_sea_realisation_against_the_spectrum() -> None:
    """Significant height H_m0 = 4 sqrt(m0) of each realisation within 5 % of H_s (the band
    holds 98-99 % of m0, and the bin-drawn frequencies sample S by quadrature), and the
    variance of the record's Welch spectrum in three bands, each a whole number of the 32
    frequency bins (6, 6 and 20 bins from 0.5 w_p), within 10 % of the spectrum's."""
    for kind in ("pm", "jonswap"):
        for seed in range(4):
            sea = Sea(spectrum=kind, significant_height=1.2, peak_period=6.0, seed=seed)
            comps = sea_components(sea)
            assert len(comps) == 32
            t = np.arange(0.0, 4 * 3600.0, 0.25)
            z = np.zeros_like(t)
            for a, w, ph in comps:
                z += a * np.cos(w * t + ph)
            assert significant_height(z) == pytest.approx(1.2, rel=0.05), (kind, seed)
            f, pxx = welch(z, fs=4.0, nperseg=8192)
            om = 2 * math.pi * f
            s = spectrum(om, 1.2, 6.0, kind)
            wp = 2 * math.pi / 6.0
            edges = 0.5 + 2.5 / 32 * np.array([0, 6, 12, 32])
            for lo, hi in zip(edges[:-1], edges[1:], strict=True):
                band = (om >= lo * wp) & (om < hi * wp)
                ratio = pxx[band].sum() / (2 * math.pi) / s[band].sum()
                assert ratio == pytest.approx(1.0, abs=0.10), (kind, seed, lo, ratio)


def test_spectrum_integrates_to_hs() -> None:
    """m0 = H_s^2 / 16 for both forms (DNV-RP-C205 Eq. 3.5.5; the JONSWAP normalisation
    1 - 0.287 ln gamma holds to about 1 % for gamma = 3.3)."""
    om = np.linspace(1e-3, 20.0, 200001)
    for kind in ("pm", "jonswap"):
        m0 = np.trapezoid(spectrum(om, 2.0, 8.0, kind), om)
        assert 4 * math.sqrt(m0) == pytest.approx(2.0, rel=0.01)


def test_pierson_moskowitz_relations_at_beaufort_4() -> None:
    hs, tp = pm_sea(7.0)
    assert hs == pytest.approx(0.21 * 49 / 9.80665)
    assert tp == pytest.approx(2 * math.pi * 7.0 / (0.877 * 9.80665))
    assert 0.9 < hs < 1.2  # WMO's probable wave height at Beaufort 4: 1 m


def test_a_sea_reaches_the_deck() -> None:
    cfg = Config()
    env = dataclasses.replace(cfg.environment, sea=Sea(spectrum="jonswap", seed=3))
    params = pack_plant_params(dataclasses.replace(cfg, environment=env))
    assert params[0, P_NWAVES] == 32
    z = platform_height(np.arange(0.0, 1800.0, 0.5), params)[:, 0]
    assert significant_height(z) == pytest.approx(1.0, rel=0.10)


def test_bad_world_options_name_their_field() -> None:
    with pytest.raises(ConfigError, match="environment.turbulence.model"):
        from_dict(Config, {"environment": {"turbulence": {"model": "gusty"}}})
    with pytest.raises(ConfigError, match="environment.sea.components"):
        from_dict(Config, {"environment": {"sea": {"components": 0}}})
