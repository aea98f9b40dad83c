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
from buoyland.plant.environment import density_at, platform_height
from buoyland.plant.layout import (
    NX,
    P_GUST,
    P_INFLOW,
    P_LIFT,
    P_MASS,
    P_NOISE_ID,
    P_NOISE_SEED,
    P_NWAVES,
    P_R,
    P_TURB,
)
from buoyland.plant.params import hover_state, pack_plant_params
from buoyland.plant.sea import pm_sea, sea_components, significant_height, spectrum
from buoyland.plant.turbulence import (
    INTENSITY_W20,
    NT,
    dryden_psd,
    dryden_scales,
    gust_step,
    inflow_factor,
)
from helpers import step_estimator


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


@pytest.mark.slow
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


@pytest.mark.slow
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


# --- the moving deck -----------------------------------------------------------------------


def _deck_config(waves: tuple, tn: float = 1.5, zeta: float = 0.15, direction: float = 30.0,
                 gear: str = "point", **gear_kw) -> Config:  # fmt: skip
    from buoyland.config import DeckMotion, LandingGear, Wave

    cfg = Config()
    plat = dataclasses.replace(
        cfg.environment.platform,
        deck_height=0.5,
        waves=tuple(Wave(amplitude=a, period=t, phase_deg=ph) for a, t, ph in waves),
        motion=DeckMotion(model="slope", wave_direction_deg=direction, natural_period=tn,
                          damping=zeta),
    )  # fmt: skip
    veh = dataclasses.replace(cfg.vehicle, landing_gear=LandingGear(model=gear, **gear_kw))
    return dataclasses.replace(
        cfg, vehicle=veh, environment=dataclasses.replace(cfg.environment, platform=plat)
    )


@pytest.mark.parametrize("period", [3.0, 6.0, 12.0])
def test_deck_roll_and_pitch_follow_the_response_model(period: float) -> None:
    """One sinusoid of 0.4 m from 30 deg: the deck's slope, measured from the surface heights
    20 cm either side of its centre, is a sinusoid of amplitude a k |H(w)| (k = w^2/g) lagging
    the wave slope by arg H, H = 1 / (1 - r^2 + 2 j zeta r), along the travel (210 deg); fitted
    amplitude within 0.5 %, phase within 0.5 deg (the plane is exact; the fit is least
    squares over 20 periods at 50 samples each)."""
    from buoyland.plant.environment import surface_below

    cfg = _deck_config(((0.4, period, 40.0),))
    p = pack_plant_params(cfg)[0]
    w = 2 * math.pi / period
    t = np.linspace(0.0, 20 * period, 1000, endpoint=False)
    d = 0.2
    gn = np.array([(surface_below(tt, d, 0.0, p)[0] - surface_below(tt, -d, 0.0, p)[0]) / (2 * d)
                   for tt in t])  # fmt: skip
    ge = np.array([(surface_below(tt, 0.0, d, p)[0] - surface_below(tt, 0.0, -d, p)[0]) / (2 * d)
                   for tt in t])  # fmt: skip
    beta = math.radians(210.0)
    along = gn * math.cos(beta) + ge * math.sin(beta)
    across = -gn * math.sin(beta) + ge * math.cos(beta)
    assert np.max(np.abs(across)) < 1e-12  # long-crested: no slope across the travel
    # least squares: along = A sin(w t + phase0) + B cos(w t + phase0)
    base = w * t + math.radians(40.0)
    m = np.column_stack([np.sin(base), np.cos(base)])
    (sa, ca), *_ = np.linalg.lstsq(m, along, rcond=None)
    r = w / (2 * math.pi / 1.5)
    h = 1.0 / complex(1 - r * r, 2 * 0.15 * r)
    assert math.hypot(sa, ca) == pytest.approx(0.4 * w * w / 9.80665 * abs(h), rel=0.005)
    lag = -math.atan2(ca, sa)  # along = |.| sin(base - lag)
    assert math.degrees(lag) == pytest.approx(math.degrees(-np.angle(h)), abs=0.5)


def _sea_deck_params() -> np.ndarray:
    """A 32-component JONSWAP deck that rolls and pitches with the waves (the sea world's)."""
    cfg = _deck_config(((0.3, 8.0, 10.0),))
    env = dataclasses.replace(cfg.environment, sea=Sea(spectrum="jonswap", seed=5))
    return pack_plant_params(dataclasses.replace(cfg, environment=env))


def test_the_row_s_slope_terms_are_the_response_model_s() -> None:
    """The deck's slope reads each component's terms from the row (packed once): the gain
    g = a k |H(w)| and lag arg H as the coefficients g cos(lag) of sin(w t + phase) and
    -g sin(lag) of its cosine. Against g sin(w t + phase - lag) evaluated at every call from
    the response model, at 200 times of a 33-component sea: the slope and its rate agree to
    1e-13 of their largest (the two forms round apart: each term is to 1e-16 of g, 33 of them,
    summed on angles up to w t = 900 rad whose own rounding is 1e-13 rad). The coefficients
    agree with H = 1 / (1 - r^2 + 2 j zeta r) evaluated in complex arithmetic to 1e-14. The
    deck's plane (its heave and slope from one pass) is the heave's and the slope's own, to the
    bit for the heave and to 1e-15 of the slope's largest."""
    from buoyland.plant.environment import deck_plane_p, deck_slope_p, platform_height_p
    from buoyland.plant.layout import (
        P_DECK_WN,
        P_DECK_ZETA,
        P_SLOPE_COS,
        P_SLOPE_SIN,
        P_WAVE_DIR,
        P_WAVES,
    )

    p = _sea_deck_params()[0]
    wn, zeta, n = p[P_DECK_WN], p[P_DECK_ZETA], int(p[P_NWAVES])
    assert n == 33
    got, want, plane, own = [], [], [], []
    for t in np.linspace(0.0, 300.0, 200):
        slope = rate = 0.0
        for k in range(n):
            a, w, ph = p[P_WAVES + 3 * k : P_WAVES + 3 * k + 3]
            r = w / wn
            re, im = 1.0 - r * r, 2.0 * zeta * r
            gain = a * (w * w / 9.80665) / math.sqrt(re * re + im * im)
            arg = w * t + ph - math.atan2(im, re)
            slope += gain * math.sin(arg)
            rate += gain * w * math.cos(arg)
        cb, sb = math.cos(p[P_WAVE_DIR]), math.sin(p[P_WAVE_DIR])
        want.append((slope * cb, slope * sb, rate * cb, rate * sb))
        got.append(deck_slope_p(t, p))
        h, gn, ge = deck_plane_p(t, p)
        assert h == platform_height_p(t, p)
        plane.append((gn, ge))
        own.append(got[-1][:2])
    got_a, want_a = np.array(got), np.array(want)
    scale = np.abs(want_a).max(axis=0)
    assert np.all(np.abs(got_a - want_a).max(axis=0) <= 1e-13 * scale)
    assert np.all(np.abs(np.array(plane) - np.array(own)).max(axis=0) <= 1e-15 * scale[:2])
    for k in range(n):
        a, w, _ = p[P_WAVES + 3 * k : P_WAVES + 3 * k + 3]
        h = 1.0 / complex(1.0 - (w / wn) ** 2, 2.0 * zeta * w / wn)
        gain, lag = a * w * w / 9.80665 * abs(h), -np.angle(h)
        assert p[P_SLOPE_SIN + k] == pytest.approx(gain * math.cos(lag), abs=1e-14 * gain)
        assert p[P_SLOPE_COS + k] == pytest.approx(-gain * math.sin(lag), abs=1e-14 * gain)


def test_the_deck_planes_of_a_step_leave_the_integration_to_rounding() -> None:
    """Over a rolling deck the integrator takes the deck's planes of an RK4 step's three
    times from one cosine and sine a component (:func:`deck_planes_p`). A vehicle drifting
    off the edge of a heaving, rolling 33-component deck 4 m above its mean height, with
    turbulence off and the motors at hover: 150 control steps of :func:`step_batch` against
    plain :func:`rk4` steps, which evaluate the surface in every stage, agree to 1e-12 of each
    state's scale (position 1 m, the rest their own size; measured: the rotation's rounding,
    1e-16 of a plane, reaches the state only through the ground effect), on the deck and after
    it has left it; the specific force and the sensors' errors from a given plane are those
    evaluated where needed to the bit. The planes themselves are :func:`deck_plane_p`'s to
    1e-15 of the sum of their terms' sizes (the heave's amplitudes, the slope's gains) times
    their angles' (1 + w t rad): the rounding of ``w t + phase``, 1.1e-16 of it, is each
    form's own (at t = 40 s it is 200 rad), the rotation's two turns add 2e-16."""
    from buoyland.plant.dynamics import (
        clearance,
        rk4,
        specific_force_into,
        specific_force_on,
        step_batch,
    )
    from buoyland.plant.environment import (
        NO_PLANE,
        deck_plane_p,
        deck_planes_p,
        over_deck_p,
    )
    from buoyland.sensors.models import SP_BARO_GE, SP_BARO_WIND, SP_MAG_DIST, _mag_baro_errors

    p = _sea_deck_params()
    from buoyland.plant.layout import P_SLOPE_COS, P_SLOPE_SIN, P_WAVES

    n = int(p[0, P_NWAVES])  # each term's size and frequency: its angle's rounding is its own
    amp, w = p[0, P_WAVES : P_WAVES + 3 * n : 3], p[0, P_WAVES + 1 : P_WAVES + 3 * n : 3]
    gain = np.hypot(p[0, P_SLOPE_SIN : P_SLOPE_SIN + n], p[0, P_SLOPE_COS : P_SLOPE_COS + n])
    x0 = hover_state(Config(), 0.6, 0.3, 0.5 + 4.0)[None, :]
    x0[0, 3] = 0.8  # drifting North: off the deck's 1 m radius after about half a second
    x, ref = x0.copy(), x0[0].copy()
    from buoyland.plant.layout import P_CMQ, P_ETA_R3_JT, P_KM, P_TAU
    from buoyland.plant.params import steady_input

    # the inputs that hold the hover's rotor speed (Eq. 7-111): thrust near the weight
    d = p[0, P_CMQ] * density_at(4.5, p[0]) * math.pi * p[0, P_R] ** 5
    u = np.full((1, 4), steady_input(x0[0, 12], p[0, P_KM], p[0, P_TAU], d, p[0, P_ETA_R3_JT]))
    status, ev_t, ev_x = np.zeros(1, np.int64), np.zeros(1), np.zeros((1, NX))
    work, wref, xn = np.zeros((1, 6, NX)), np.zeros((5, NX)), np.zeros(NX)
    dt, nsub, on_deck = 0.01, 2, []
    for k in range(150):
        t = 40.0 + k * dt
        on_deck.append(over_deck_p(ref[0], ref[1], p[0]))
        step_batch(x, u, p, t, dt, nsub, status, ev_t, ev_x, work)
        h = dt / nsub
        ts = t
        for _ in range(nsub):
            rk4(ref, u[0], p[0], ts, h, wref, xn)
            assert clearance(xn, ts + h, p[0])[0] > 0.0
            ref[:] = xn
            ts += h
        assert status[0] == 0
        np.testing.assert_allclose(x[0], ref, rtol=1e-12, atol=1e-12, err_msg=str(k))
        planes = deck_planes_p(t, dt, p[0].copy())
        for plane_i, ti in zip(planes, (t, t + 0.5 * dt, t + dt), strict=True):
            direct = deck_plane_p(ti, p[0])
            turns = 1.0 + w * ti  # the angle's size (rad): its rounding, 1.1e-16 of it
            assert abs(plane_i[0] - direct[0]) <= 1e-15 * float(np.sum(np.abs(amp) * turns))
            assert max(abs(plane_i[1] - direct[1]), abs(plane_i[2] - direct[2])) <= (
                1e-15 * float(np.sum(gain * turns))
            )
        plane = deck_plane_p(t, p[0])
        f_ref, f_on = np.zeros(3), np.zeros(3)
        specific_force_into(ref, u[0], p[0], t, np.zeros(NX), f_ref)
        specific_force_on(ref, u[0], p[0], t, np.zeros(NX), f_on, plane)
        assert np.array_equal(f_ref, f_on)
        c = np.zeros(64)  # a sensor row with the deck's magnetic and pressure errors on
        c[SP_MAG_DIST], c[SP_BARO_GE], c[SP_BARO_WIND] = 0.05, 1.0, 1.0
        errors = _mag_baro_errors(ref, c, p[0], t, plane)
        assert errors == _mag_baro_errors(ref, c, p[0], t, NO_PLANE)
        assert (errors[0] != 0.0) == over_deck_p(ref[0], ref[1], p[0])  # the deck's own
    assert any(on_deck) and not all(on_deck)


def test_the_deck_s_angles_carried_from_step_to_step_are_evaluated_ones_to_rounding() -> None:
    """Each RK4 step takes its components' angles at its start from the last step's end
    (:func:`deck_planes_p`'s slots), evaluated afresh after PHASE_CARRY such steps. Over a whole
    mission's 15,000 steps of 0.01 s, for a heave-only deck of three sinusoids (Section 8-1's
    kind) and the rolling 33-component sea deck, every plane is :func:`deck_plane_p`'s within
    the rounding of each term's angle, 1.1e-16 of (1 + w t rad) as in the rotations' test
    above, plus two units in the last place for each of the carry's 2 PHASE_CARRY rotations
    at most (each rounds the cosine and sine): 1.1e-16 (1 + w t + 4 PHASE_CARRY) of the
    terms' sizes. A step taken again from the
    same start (a touchdown's) finds the same angles: the same planes to the bit; the
    sensors' plane at a step's end (:func:`deck_plane_now`) is the plant's, and away from
    the slots' times it is evaluated (deck_plane_p's own)."""
    from buoyland.config import DeckMotion
    from buoyland.plant.environment import (
        PHASE_CARRY,
        deck_plane_now,
        deck_plane_p,
        deck_planes_p,
    )
    from buoyland.plant.layout import (
        P_DECK_TILT,
        P_PH_LEFT,
        P_PH_T,
        P_SLOPE_COS,
        P_SLOPE_SIN,
        P_WAVES,
    )

    heave = _deck_config(((0.5, 6.0, 30.0), (0.4, 8.0, 100.0), (0.2, 12.0, 200.0)))
    heave = dataclasses.replace(heave, environment=dataclasses.replace(
        heave.environment, platform=dataclasses.replace(
            heave.environment.platform, motion=DeckMotion())))  # fmt: skip
    rows = {"heave": pack_plant_params(heave)[0], "sea": _sea_deck_params()[0]}
    assert rows["heave"][P_DECK_TILT] == 0.0 and rows["sea"][P_DECK_TILT] != 0.0
    for name, p in rows.items():
        n = int(p[P_NWAVES])
        amp, w = p[P_WAVES : P_WAVES + 3 * n : 3], p[P_WAVES + 1 : P_WAVES + 3 * n : 3]
        gain = np.hypot(p[P_SLOPE_SIN : P_SLOPE_SIN + n], p[P_SLOPE_COS : P_SLOPE_COS + n])
        dt, fresh = 0.01, 0
        for k in range(15000):
            t = k * dt
            again = p.copy()
            planes = deck_planes_p(t, dt, p)
            assert deck_planes_p(t, dt, again) == planes, (name, k)  # the same start again
            slot = int(np.argmin(np.abs(p[P_PH_T : P_PH_T + 2] - (t + dt))))  # of t + dt
            fresh += p[P_PH_LEFT + slot] == PHASE_CARRY
            for plane_i, ti in zip(planes, (t, t + 0.5 * dt, t + dt), strict=True):
                direct = deck_plane_p(ti, p)
                units = 1.1e-16 * (1.0 + w * ti + 4 * PHASE_CARRY)
                assert abs(plane_i[0] - direct[0]) <= float(np.sum(np.abs(amp) * units)), (
                    name, k)  # fmt: skip
                assert max(abs(plane_i[1] - direct[1]), abs(plane_i[2] - direct[2])) <= (
                    float(np.sum(gain * units))), (name, k)  # fmt: skip
            if k % 37 == 0:  # from the slot of t + dt, unless it is to be evaluated afresh
                end = deck_plane_now((k + 1) * dt, p)
                held = p[P_PH_LEFT + slot] > 0.0
                assert end == (planes[2] if held else deck_plane_p((k + 1) * dt, p))
                assert deck_plane_now(t + 0.3 * dt, p) == deck_plane_p(t + 0.3 * dt, p)
        assert fresh == -(-15000 // (PHASE_CARRY + 1)), name  # afresh after PHASE_CARRY carried


def test_the_feet_on_a_moving_deck_see_the_same_surface_from_a_given_plane() -> None:
    """With landing-gear feet, the contact force sums the four feet's surface (and, for the
    feet that touch, the deck's rates) at one time: from the plane handed over by the
    integrator or evaluated foot by foot, the derivative, the feet's clearance and the
    contact judgement are equal to the last bit. 300 random states within 10 cm of a
    heaving, rolling 33-component deck (tilted, moving, some feet in it), at random times.
    Then 20 control steps of the contact phase against plain RK4 steps that evaluate the
    surface in every stage: the same judgement, the states to 1e-12 (the phase takes a
    step's planes from one cosine and sine a component, :func:`deck_planes_p`, which round
    apart from the direct evaluation by about 1e-16 of a plane)."""
    from buoyland.config import LandingGear
    from buoyland.plant.contact import (
        feet_clearance,
        feet_clearance_on,
        judge_contact,
        judge_contact_on,
    )
    from buoyland.plant.dynamics import derivative, derivative_on
    from buoyland.plant.environment import deck_plane_p

    cfg = _deck_config(((0.3, 8.0, 10.0),))
    veh = dataclasses.replace(cfg.vehicle, landing_gear=LandingGear(model="feet"))
    env = dataclasses.replace(cfg.environment, sea=Sea(spectrum="jonswap", seed=5))
    p = pack_plant_params(dataclasses.replace(cfg, vehicle=veh, environment=env))[0]
    rng = np.random.default_rng(4)
    touching = 0
    for _ in range(300):
        t = rng.uniform(0.0, 300.0)
        plane = deck_plane_p(t, p)
        x = hover_state(Config(), *rng.uniform(-0.6, 0.6, 2), 1.0)
        x[2] = -(plane[0] + Config().vehicle.gear_height + rng.uniform(-0.1, 0.1))
        x[3:6], x[6:9], x[9:12] = rng.normal(0, 0.5, 3), rng.normal(0, 0.1, 3), rng.normal(0, 1, 3)
        u = rng.uniform(0.0, 5.0, 4)
        a, b = np.zeros(NX), np.zeros(NX)
        derivative(x, u, p, t, a)
        derivative_on(x, u, p, t, b, plane)
        assert np.array_equal(a, b)
        assert feet_clearance(x, t, p) == feet_clearance_on(x, t, p, plane)
        touching += feet_clearance(x, t, p)[0] < 0.0
        p1, p2 = p.copy(), p.copy()
        assert judge_contact(x, t, t - 0.5, p1) == judge_contact_on(x, t, t - 0.5, p2, plane)
        assert np.array_equal(p1, p2)
    assert 50 < touching < 250  # both cases drawn
    # the contact phase's control steps against plain RK4 steps and the judgement
    from buoyland.plant.dynamics import CONTACT, contact_phase, rk4
    from buoyland.plant.layout import P_ROT_H

    for _ in range(10):
        t0 = rng.uniform(0.0, 300.0)
        x = hover_state(Config(), *rng.uniform(-0.3, 0.3, 2), 1.0)
        x[2] = -(deck_plane_p(t0, p)[0] + Config().vehicle.gear_height - 0.005)
        ref, pa, pb = x.copy(), p.copy(), p.copy()
        work, wref, xn = np.zeros((6, NX)), np.zeros((5, NX)), np.zeros(NX)
        code_ref = CONTACT
        for k in range(20):
            t = t0 + k * 0.01
            code = contact_phase(x, pa, t, 0.01, 2, work, t0)
            ts, h = t, 0.01 / 2
            for _s in range(2):
                if code_ref == CONTACT:
                    rk4(ref, np.zeros(4), pb, ts, h, wref, xn)
                    ref[:] = xn
                    ts += h
                    code_ref = judge_contact(ref, ts, t0, pb) or CONTACT  # 0: undecided
            assert code == code_ref
            # the deck's planes of a step from its rotations (to rounding, as in flight)
            np.testing.assert_allclose(x, ref, rtol=1e-12, atol=1e-12)
            # the contact's bookkeeping (the feet's highest lift since the touch) likewise
            np.testing.assert_allclose(pa[:P_ROT_H], pb[:P_ROT_H], rtol=1e-12, atol=1e-12)
            if code != CONTACT:
                break


def _drop(cfg: Config, v0: float, dt: float, nsub: int, t_end: float, x0=None):
    """Drop the vehicle level, motors off, from 1 mm above a still deck at ``v0`` down."""
    from buoyland.plant.dynamics import CONTACT, FLYING, step_batch

    p = pack_plant_params(cfg)
    x = np.zeros((1, NX)) if x0 is None else x0.copy()
    if x0 is None:
        x[0, 2] = -(0.5 + cfg.vehicle.gear_height + 1e-3)
        x[0, 5] = v0
    status = np.zeros(1, dtype=np.int64)
    ev_t, ev_x = np.full(1, np.nan), np.full((1, NX), np.nan)
    work = np.zeros((1, 6, NX))
    u = np.zeros((1, 4))
    t, ts, zs, ws = 0.0, [], [], []
    while t < t_end and status[0] in (FLYING, CONTACT):
        step_batch(x, u, p, t, dt, nsub, status, ev_t, ev_x, work)
        t += dt
        ts.append(t)
        zs.append(x[0, 2])
        ws.append(x[0, 5])
    return np.array(ts), np.array(zs), np.array(ws), status[0], ev_t[0], p[0], ev_x[0]


def _kelvin_voigt(v0: float, c: float, k: float = 800.0, m: float = 0.5 / 4):
    """The penetration d(t) and its rate of one foot carrying a quarter of the mass on a
    spring-damper with gravity, m d'' = m g - k d - c d', from d = 0, d' = v0 (valid while the
    force k d + c d' is positive)."""
    g = 9.80665
    wn = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta**2)
    ds = m * g / k
    a_, b_ = -ds, (v0 - zeta * wn * ds) / wd

    def d(t: float) -> float:
        return ds + math.exp(-zeta * wn * t) * (a_ * math.cos(wd * t) + b_ * math.sin(wd * t))

    def dd(t: float) -> float:
        e = math.exp(-zeta * wn * t)
        return e * ((-zeta * wn * a_ + wd * b_) * math.cos(wd * t)
                    + (-zeta * wn * b_ - wd * a_) * math.sin(wd * t))  # fmt: skip

    return d, dd, wd, ds


@pytest.mark.parametrize("damping", [10.0, 1.0])
def test_a_foot_dropped_at_half_a_metre_per_second_bounces_as_the_spring_damper_predicts(
    damping: float,
) -> None:
    """Four feet meeting a still deck at 0.5 m/s, the vehicle level and its motors off: each
    carries a quarter of the mass on k = 800 N/m and the damping c, so its penetration obeys
    the spring-damper with gravity (:func:`_kelvin_voigt`) from d = 0, d' = 0.5 m/s while the
    force k d + c d' stays positive. The plant, at a 0.1 ms step, against the analytic:

    * c = 10 N s/m (the default, damping ratio 0.5): deepest penetration and its time within
      1 %; the force never falls to zero, so the feet never leave the deck and settle at the
      static deflection m g / 4k = 1.53 mm (within 2 % after 0.3 s);
    * c = 1 N s/m (ratio 0.05): the feet leave the deck when the force reaches zero, at the
      analytic time and speed within 1 %."""
    from scipy.optimize import brentq

    cfg = _deck_config((), gear="feet", damping=damping)
    k, c = 800.0, damping
    ts, zs, ws, status, t_ev, p, x_ev = _drop(cfg, 0.5, 1e-4, 1, 0.3)
    # the feet start 1 mm up: they meet the deck at sqrt(0.5^2 + 2 g 1 mm) = 0.519 m/s
    assert x_ev[5] == pytest.approx(math.sqrt(0.25 + 2 * 9.80665e-3), rel=1e-3)
    d, dd, wd, ds = _kelvin_voigt(x_ev[5], c)
    depth = zs + 0.5 + cfg.vehicle.gear_height  # the feet's penetration (deck at 0.5 m)
    tc = ts - t_ev
    t_max = brentq(dd, 1e-4, math.pi / wd)
    assert depth[tc >= 0].max() == pytest.approx(d(t_max), rel=0.01)
    assert tc[np.argmax(depth)] == pytest.approx(t_max, rel=0.01)
    grid = np.linspace(1e-4, 2 * math.pi / wd, 4000)
    force = np.array([k * d(t) + c * dd(t) for t in grid])
    if damping == 10.0:
        assert force.min() > 0  # no separation in the analytic model either
        assert depth[-1] == pytest.approx(ds, rel=0.02)
        assert p[P_LIFT] <= 0.0  # no foot ever rose above the deck
        return
    first = np.flatnonzero(force <= 0)[0]
    t_sep = brentq(lambda t: k * d(t) + c * dd(t), grid[first - 1], grid[first])
    leave = np.flatnonzero((tc > t_max) & (depth * k + c * ws <= 0))[0]
    assert tc[leave] == pytest.approx(t_sep, rel=0.01)
    assert ws[leave] == pytest.approx(dd(t_sep), rel=0.01)


def test_bounce_and_landing_are_told_apart_at_the_mission_step() -> None:
    """At the missions' step (10 ms, two RK4 steps): the 0.5 m/s drop on the default feet
    ends landed; a 3 m/s drop on lightly damped feet (c = 1 N s/m) throws the vehicle well
    over the 5 cm bounce height, and ends bounced."""
    from buoyland.plant.dynamics import BOUNCED, LANDED

    *_, status, _, _, _ = _drop(_deck_config((), gear="feet"), 0.5, 0.01, 2, 3.0)
    assert status == LANDED
    *_, status, _, p, _ = _drop(_deck_config((), gear="feet", damping=1.0), 3.0, 0.01, 2, 3.0)
    assert status == BOUNCED and p[P_LIFT] > 0.2


def test_the_mission_step_resolves_the_contact():
    """At the missions' 5 ms RK4 step the same drop reaches the same depth within 3 %."""
    cfg = _deck_config((), gear="feet")
    fine = _drop(cfg, 0.5, 1e-4, 1, 0.1)
    coarse = _drop(cfg, 0.5, 0.01, 2, 0.1)
    gear = cfg.vehicle.gear_height
    assert (coarse[1] + 0.5 + gear).max() == pytest.approx((fine[1] + 0.5 + gear).max(), rel=0.03)


@pytest.mark.slow
def test_touchdown_on_feet_does_not_depend_on_the_step():
    """Five Beaufort 4 sea-world missions (IBKS, the estimators; campaign seed 1, samples 0,
    1, 5, 9 and 24) at one (the default) and at eight RK4 steps per control step:

    * the sink rate at the first touch agrees within 1e-3 m/s (the flight before it agrees
      to 1e-4 m/s over 40 such missions, the closed loop's own spread). Before the feet's
      forces were kept out of the flight, the stages that reached past the deck felt their
      damping (c v at zero depth): samples 1 and 24 came down at 0.4365 and 1.0928 m/s at two
      steps, 0.4403 and 1.1017 at eight;
    * the largest tilt on the feet agrees within 0.3 deg (40 missions: within 0.26 deg). The
      feet's touches and lifts are jumps in the force that RK4 steps across, first order in
      the step there, so the contact phase takes four RK4 steps per plant step; at the plant's
      own step samples 0, 5 and 9 tilted 29.4, 15.8 and 27.3 deg, against 30.0, 16.3 and 29.0
      at sixteen."""
    from buoyland.campaign import CampaignSpec
    from buoyland.campaign.core import run_chunk
    from buoyland.config import to_dict

    spec = CampaignSpec(samples=100, controllers=("ibks",), estimator="ekf", seed=1, world="sea")
    runs = []
    for nsub in (1, 8):
        base = to_dict(Config())
        base["simulation"]["plant_substeps"] = nsub
        rows = run_chunk(spec.as_dict(), base, "ibks", [0, 1, 5, 9, 24], 1)
        assert all(r["status"] == "landed" for r in rows)
        runs.append(rows)
    for a, b in zip(*runs, strict=True):
        assert a["ZDTD_mps"] == pytest.approx(b["ZDTD_mps"], abs=1e-3), a["sample"]
        assert a["peak_tilt_deg"] == pytest.approx(b["peak_tilt_deg"], abs=0.3), a["sample"]


def test_touching_down_near_the_edge_at_speed_slides_off_and_tipping_is_seen():
    """2 m/s sideways 15 cm inside the deck edge: friction (mu 0.5, about 4.9 m/s^2) cannot stop
    it within the 0.41 m it would need, and it slides off. Rolled 40 deg onto one foot it
    rights itself (the centre of mass is inboard of the foot: the gear tips only past
    atan(0.15 / 0.1) = 56 deg), unless it comes down rolling at 12 rad/s, which carries it over
    the foot onto its side (tilt past 60 deg)."""
    from buoyland.plant.dynamics import LANDED, SLID, TIPPED

    cfg = _deck_config((), gear="feet")
    x = np.zeros((1, NX))
    x[0, 0] = 0.85
    x[0, 2] = -(0.5 + cfg.vehicle.gear_height + 1e-3)
    x[0, 3], x[0, 5] = 2.0, 0.3
    *_, status, _, _, _ = _drop(cfg, 0.0, 0.01, 2, 3.0, x0=x)
    assert status == SLID
    for rate, expect in ((0.0, LANDED), (12.0, TIPPED)):
        x = np.zeros((1, NX))
        x[0, 6] = math.radians(40.0)
        # the lowest foot (rotor 3, +y) 1 mm above the deck
        x[0, 2] = -(0.5 + 0.1 * math.cos(x[0, 6]) + 0.15 * math.sin(x[0, 6]) + 1e-3)
        x[0, 5], x[0, 9] = 0.3, rate
        *_, status, _, _, _ = _drop(cfg, 0.0, 0.01, 2, 3.0, x0=x)
        assert status == expect, rate


# --- sensors with their faults ------------------------------------------------------------


def _faulty(**faults) -> Config:
    from buoyland.config import SensorFaults

    cfg = Config()
    quiet = dataclasses.replace(
        cfg.sensors,
        accelerometer=dataclasses.replace(cfg.sensors.accelerometer, bias=0.0, noise_std=0.0),
        gyroscope=dataclasses.replace(cfg.sensors.gyroscope, bias=0.0, noise_std=0.0),
        magnetometer=dataclasses.replace(cfg.sensors.magnetometer, noise_std=0.0),
        barometer=dataclasses.replace(cfg.sensors.barometer, noise_std=0.0),
        faults=SensorFaults(**faults),
    )
    return dataclasses.replace(cfg, sensors=quiet)


def _measure(cfg: Config, x: np.ndarray, steps: int = 1, params=None):
    from buoyland.sensors.models import SensorSuite

    n = x.shape[0]
    suite = SensorSuite(cfg, n, np.arange(n) + 5)
    params = pack_plant_params(cfg, n) if params is None else params
    u = np.tile(_hover_inputs(cfg), (n, 1))
    work = np.zeros((n, 6, NX))
    for k in range(steps):
        suite.measure(x, u, params, 0.01 * k, k, work)
    return suite


def _hover_inputs(cfg: Config) -> np.ndarray:
    from buoyland.plant.layout import P_ETA_R3_JT, P_KM, P_TAU
    from buoyland.plant.params import steady_input

    p = pack_plant_params(cfg)[0]
    om = hover_state(cfg, 0, 0, 20.0)[12]
    d = cfg.vehicle.moment_coefficient * 1.225 * math.pi * cfg.vehicle.rotor_radius**5
    return np.full(4, steady_input(om, p[P_KM], p[P_TAU], d, p[P_ETA_R3_JT]))


def test_imu_bias_random_walk_grows_as_sigma_sqrt_t() -> None:
    """After 10 s of 100 Hz steps each bias's walk has variance sigma^2 t over 400 vehicles
    (the estimate's standard error is 7 %: sqrt(2/400); 25 % bounds are 3.5 of them)."""
    cfg = _faulty(accelerometer_bias_walk=0.002, gyroscope_bias_walk=1e-4)
    x = np.tile(hover_state(cfg, 0, 0, 20.0), (400, 1))
    suite = _measure(cfg, x, steps=1000)
    assert np.var(suite.walk[:, :3]) == pytest.approx(0.002**2 * 10.0, rel=0.25)
    assert np.var(suite.walk[:, 3:]) == pytest.approx(1e-4**2 * 10.0, rel=0.25)


def test_scale_factor_and_misalignment_act_on_the_true_specific_force() -> None:
    """A vehicle at rest in hover reads A = (I + diag(sf) + [m]x) (0, 0, -g_eff): the z axis
    by (1 + sf_z), x and y by the misalignment's cross terms, each vehicle its own draws."""
    from buoyland.sensors.models import SP_MIS, SP_SF

    clean = _measure(_faulty(), np.tile(hover_state(Config(), 0, 0, 20.0), (3, 1)))
    cfg = _faulty(scale_factor_std=0.01, misalignment_std=0.005)
    suite = _measure(cfg, np.tile(hover_state(cfg, 0, 0, 20.0), (3, 1)))
    fz = clean.imu[:, 2]
    sf, m = suite.params[:, SP_SF : SP_SF + 3], suite.params[:, SP_MIS : SP_MIS + 3]
    np.testing.assert_allclose(suite.imu[:, 2], (1 + sf[:, 2]) * fz, rtol=1e-9)
    np.testing.assert_allclose(suite.imu[:, 0], m[:, 1] * fz, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(suite.imu[:, 1], -m[:, 0] * fz, rtol=1e-6, atol=1e-12)
    assert len({round(v, 12) for v in sf[:, 2]}) == 3


def test_barometer_reads_low_in_ground_effect_and_in_wind() -> None:
    """Hovering with its underside 2 cm over a still deck the baro reads low by
    C (GE - 1) v_h^2 / 2g (Eq. 3-28's thrust excess at the rotor plane, v_h^2 = m g /
    (8 rho pi R^2)); in a 6 m/s wind by C_w V^2 / 2g; the magnetometer by D e^(-h/2 m) over
    the deck."""
    from buoyland.plant.rotors import ground_effect_ratio

    cfg = _faulty(baro_ground_effect=0.5, magnetometer_disturbance=0.02)
    x = hover_state(cfg, 0, 0, 0.02 + cfg.vehicle.gear_height)[None, :]
    suite = _measure(cfg, x)
    p = pack_plant_params(cfg)[0]
    h = -x[0, 2]
    rho = density_at(h, p)
    vh2 = 0.5 * 9.80665 / (8 * rho * math.pi * 0.1**2)
    ge = ground_effect_ratio(h + cfg.vehicle.rotor_plane_height, 0.1)
    assert ge > 1.02
    assert suite.baro[0] - h == pytest.approx(-0.5 * (ge - 1) * vh2 / (2 * 9.80665), rel=1e-6)
    assert suite.mag[0] == pytest.approx(0.02 * math.exp(-h / 2.0), rel=1e-9)
    wind_cfg = _faulty(baro_wind_coefficient=0.1)
    wind = dataclasses.replace(wind_cfg.environment.wind, speed_ref=6.0, height_ref=20.0,
                               exponent=0.0)  # fmt: skip
    wind_cfg = dataclasses.replace(
        wind_cfg, environment=dataclasses.replace(wind_cfg.environment, wind=wind)
    )
    x = hover_state(wind_cfg, 0, 0, 20.0)[None, :]
    suite = _measure(wind_cfg, x)
    assert suite.baro[0] - 20.0 == pytest.approx(-0.1 * 36 / (2 * 9.80665), rel=1e-9)


def test_the_deck_never_rises_above_its_bound() -> None:
    """``P_DECK_TOP`` bounds the deck everywhere (the contact sums are skipped above it): a
    Beaufort 4 sea with the resonant deck motion over 30 min, sampled across the deck."""
    from buoyland.config import DeckMotion
    from buoyland.plant.environment import surface_below
    from buoyland.plant.layout import P_DECK_TOP

    cfg = Config()
    plat = dataclasses.replace(cfg.environment.platform, motion=DeckMotion(model="slope"))
    sea = Sea(spectrum="jonswap", significant_height=1.5, seed=2)
    env = dataclasses.replace(cfg.environment, platform=plat, sea=sea)
    p = pack_plant_params(dataclasses.replace(cfg, environment=env))[0]
    rng = np.random.default_rng(0)
    worst = max(
        surface_below(t, *(0.99 * rng.uniform(-0.7, 0.7, 2)), p)[0]
        for t in np.arange(0.0, 1800.0, 0.05)
    )
    assert worst <= p[P_DECK_TOP]
    assert worst > 0.3 * p[P_DECK_TOP]  # 32 crests at once: loose, not vacuous


def test_camera_delays_drawn_per_vehicle_deliver_the_frame_of_their_own_time() -> None:
    """Drawn delays (0.06..0.2 s, the thesis's range, Section 9-3): each vehicle's delay is its
    own (keyed by its seed and number, so a batch of 1 draws the same), every vehicle gets its
    frames on the batch's 10 Hz frame steps, each frame taken its own delay earlier: a vehicle
    moving North at 1 m/s sees the deck centre where it was then."""
    from buoyland.sensors.models import CAM_VALID, SensorSuite

    cfg = Config()
    sensors = dataclasses.replace(cfg.sensors, camera_delay=0.06, camera_delay_max=0.2,
                                  gps_bias_std=0.0)  # fmt: skip
    cfg = dataclasses.replace(cfg, sensors=sensors)
    n = 8
    suite = SensorSuite(cfg, n, np.arange(n) + 3)
    assert suite.delays.min() >= 6 and suite.delays.max() <= 20
    assert len(set(suite.delays)) > 3
    alone = SensorSuite(cfg, 1, np.array([3 + 5]), ids=np.array([5]))
    assert alone.delays[0] == suite.delays[5]
    params = pack_plant_params(cfg, n)
    work = np.zeros((n, 6, NX))
    x = np.tile(hover_state(cfg, 0.0, 0.0, 5.0), (n, 1))
    arrivals = 0
    for k in range(120):
        x[:, 0] = 0.01 * k  # 1 m/s North
        suite.measure(x, np.zeros((n, 4)), params, 0.01 * k, k, work)
        if suite.camera_valid_step < 0:
            continue
        arrivals += 1
        assert (k - 6) % 10 == 0  # the batch's frame steps
        taken = suite.camera_valid_steps
        np.testing.assert_array_equal(taken, np.where(k >= suite.delays, k - suite.delays, -1))
        seen = suite.camera[:, CAM_VALID] > 0.5
        assert seen.sum() == (taken >= 0).sum()
        np.testing.assert_allclose(suite.camera[seen, 0], -0.01 * taken[seen], atol=1e-12)
    # frame steps 6, 16, ..., 116; the first delivers only a vehicle whose delay is 6 steps
    assert arrivals == (12 if suite.delays.min() == 6 else 11)


@pytest.mark.parametrize("mode, error", [("arrival", 0.3), ("validity", 0.0)])
def test_the_deck_measurement_at_the_time_of_validity_during_a_fast_climb(mode, error) -> None:
    """Climbing at 3 m/s over a still deck (at MSL) with the camera 0.1 s late and the sensors
    noiseless: formed with the barometer of the step the fix arrives at (the thesis's mission),
    the deck reads 3 x 0.1 = 0.3 m high; with that of the step the image was taken at, the
    deck's true height (issue 15)."""
    from buoyland.config import MissionThresholds
    from buoyland.estimation.perfect import PerfectWithSensors
    from buoyland.mission.autoland import Mission, MissionSettings

    cfg = _faulty()
    cfg = dataclasses.replace(cfg, mission=MissionThresholds(deck_measurement=mode))
    mission = Mission(cfg, MissionSettings.from_config(cfg, start=(0.0, 0.0, 10.0),
                                                       anchors=((0.0, 0.0),)))  # fmt: skip
    est = PerfectWithSensors(cfg, 1, np.array([1]))
    mission.bind(est, 1)
    params = pack_plant_params(cfg)
    x = hover_state(cfg, 0.0, 0.0, 6.0)[None, :]
    x[0, 5] = -3.0  # body w: up at 3 m/s (level)
    out = np.zeros((1, 8))
    work = np.zeros((1, 6, NX))
    for k in range(60):
        t = 0.01 * k
        x[0, 2] = -(6.0 + 3.0 * t)
        xh, _ = step_estimator(est, t, x, np.zeros((1, 4)), params, work)
        mission.references(t, xh, out)
    frames = mission.deck_buf[0, : mission.deck_n[0]]
    assert frames.size == 5  # fixes taken at 0, 0.1, .., 0.4 s arrive by 0.59 s
    np.testing.assert_allclose(frames, error, atol=1e-9)


def test_the_validity_heave_estimate_is_carried_to_now_along_its_oscillator() -> None:
    """In the relative descent the sink command is 0.5 m/s less the deck rate (Eq. 7-107).
    With ``validity`` the heave estimate (z = 0.2 m, z_dot = 0.1 m/s, w = 1 rad/s) of an image
    taken 0.5 s ago is carried to now: z_dot cos(0.5) - z w sin(0.5) = -0.0081 m/s, so the
    command is 0.5081 m/s; ``arrival`` uses the estimate as it stands, 0.4 m/s."""
    from buoyland.config import MissionThresholds
    from buoyland.control.base import R_VFF
    from buoyland.mission.autoland import LAND_RELATIVE, Mission, MissionSettings

    class _Stub:
        sensors = type("S", (), {"camera": np.zeros((1, 4)), "camera_valid_step": -1,
                                 "baro": np.zeros(1)})()  # fmt: skip

    carried = 0.1 * math.cos(0.5) - 0.2 * math.sin(0.5)
    for mode, expect in (("arrival", 0.4), ("validity", 0.5 - carried)):
        cfg = dataclasses.replace(Config(), mission=MissionThresholds(deck_measurement=mode))
        m = Mission(cfg, MissionSettings.from_config(cfg, start=(0.0, 0.0, 10.0),
                                                     anchors=((0.0, 0.0),)))  # fmt: skip
        m.bind(_Stub(), 1)
        m.mode[:] = LAND_RELATIVE
        m.heave_valid[:] = True
        m.heave_last[0] = (0.2, 0.1, 0.0)
        m.heave_taken[:] = 0
        m.heave_omega2[:] = 1.0
        m.step = 50
        out = np.zeros((1, 8))
        x = hover_state(cfg, 0.0, 0.0, 1.5)[None, :12]
        m.references(0.5, x, out)
        assert out[0, R_VFF + 2] == pytest.approx(expect, rel=1e-12), mode
