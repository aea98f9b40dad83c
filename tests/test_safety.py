"""No vehicle lost (issue 12): a start the vehicle can fly, priority allocation at saturation,
delayed camera fixes rotated with the attitude of their time of validity, innovation gating,
and a risk figure that counts losses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from buoyland.campaign import CampaignSpec
from buoyland.campaign.core import build_chunk
from buoyland.campaign.definition import Distribution
from buoyland.config import Config
from buoyland.control.allocation import NonlinearAllocation, prioritized_mix
from buoyland.plant.dynamics import FLYING
from buoyland.sim.engine import run_batch

TILT_LIMIT_DEG = 25.0 + 5.0  # the commanded tilt limit plus the 5 deg margin


def _worst_starts(controller: str) -> dict:
    """Missions from 31 m with the 2.5 m diagonal offset in each quadrant and the yaws that
    turn the vehicle furthest from the reference (180 deg) or across it (+-90, 135 deg)."""
    offsets = [(2.5, 2.5), (-2.5, 2.5), (-2.5, -2.5), (2.5, -2.5)]
    yaws = [180.0, 90.0, -90.0, 135.0]
    batches = []
    for (x0, y0), yaw in zip(offsets, yaws, strict=True):
        dists = {
            "x0_m": Distribution("fixed", x0),
            "y0_m": Distribution("fixed", y0),
            "h0_m": Distribution("fixed", 31.0),
            "yaw0_deg": Distribution("fixed", yaw),
        }
        batches.append(dists)
    return {"batches": batches}


@pytest.mark.parametrize("controller", ["lin", "bks", "ibks", "hover"])
def test_worst_start_peak_tilt_under_30_deg(controller: str) -> None:
    """31 m, 2.5 m diagonal offset, worst initial yaw, estimators in the loop: the whole
    mission flies with a peak tilt under 25 + 5 deg and lands (issue 12)."""
    peaks, status = [], []
    for dists in _worst_starts(controller)["batches"]:
        spec = CampaignSpec(samples=2, controllers=(controller,), estimator="ekf", seed=8,
                            chunk_size=2, distributions=dists)  # fmt: skip
        b = build_chunk(spec, Config(), controller, [0, 1])
        log = run_batch(b["params"], b["x0"], b["controller"], b["allocation"], b["mission"],
                        b["dt"], b["nsub"], estimator=b["estimator"], log_every=0)  # fmt: skip
        peaks.extend(np.degrees(log.peak_tilt))
        status.extend(log.status)
    assert max(peaks) < TILT_LIMIT_DEG, peaks
    assert all(s not in (FLYING, 3, 4) for s in status), status


def _rolling_navigator(amplitude: float, omega: float, seconds: float):
    """A Navigator fed a prescribed truth: 30 m above the deck centre, rolling as
    ``amplitude sin(omega t)``; returns the fixes (North, East) it fused and the navigator."""
    from buoyland.estimation.navigation import Navigator
    from buoyland.plant.layout import hover_state, pack_plant_params

    cfg = Config()
    x = hover_state(cfg, 0.0, 0.0, 30.0)[None, :].copy()
    params = pack_plant_params(cfg, 1)
    nav = Navigator(cfg, 1, np.array([3]), x)
    work = np.zeros((1, 6, x.shape[1]))
    u_m = np.zeros((1, 4))
    dt = 1.0 / cfg.simulation.control_rate_hz
    fixes, last = [], -1.0
    for k in range(int(seconds / dt)):
        t = k * dt
        x[0, 6] = amplitude * math.sin(omega * t)
        x[0, 9] = amplitude * omega * math.cos(omega * t)
        nav.estimate(t, x, u_m, params, work)
        fix = nav.last_camera_fix()[0]
        if np.isfinite(fix[2]) and fix[2] != last:
            last = fix[2]
            fixes.append(fix[:2].copy())
    return np.array(fixes), nav


def test_camera_fix_rotated_with_attitude_of_its_validity() -> None:
    """A camera fix taken during a 7 rad/s roll (20 deg at 20 rad/s, 30 m above the target)
    lands on the true position: the relative position is rotated with the attitude estimate of
    the fix's time of validity. Rotated with the attitude one step later (the old defect) it
    was 0.07 rad off, 2 m at 30 m; with forward-Euler attitude 1 m. The tolerance, 0.3 m (1 %
    of the range), covers the Adams-Bashforth attitude error (about 0.3 deg here)."""
    fixes, nav = _rolling_navigator(math.radians(20.0), 20.0, 1.5)
    assert len(fixes) >= 12
    err = np.hypot(fixes[:, 0], fixes[:, 1])  # the true position is the target's (0, 0)
    assert err.max() < 0.3, err
    assert nav.rejections()[0, 0] == 0  # every fix is consistent: none gated out


def test_fix_ten_sigma_off_is_rejected_and_counted() -> None:
    """At hover, one camera fix moved by 10 sigma of its innovation is rejected by the
    chi-square gate and counted; the position estimate does not move toward it; the next
    fixes are taken again."""
    from buoyland.estimation.navigation import Navigator
    from buoyland.plant.layout import hover_state, pack_plant_params
    from buoyland.sensors.models import SP_CAM_B

    cfg = Config()
    x = hover_state(cfg, 0.0, 0.0, 10.0)[None, :].copy()
    params = pack_plant_params(cfg, 1)
    nav = Navigator(cfg, 1, np.array([5]), x)
    work = np.zeros((1, 6, x.shape[1]))
    u_m = np.zeros((1, 4))
    dt = 1.0 / cfg.simulation.control_rate_hz
    every = nav.sensors.camera_every
    k, s_x = 0, math.nan
    for k in range(300):  # converge
        nav.estimate(k * dt, x, u_m, params, work)
        if np.isfinite(nav.log_row()[0, 3]):
            s_x = nav.log_row()[0, 3]  # the innovation variance of the latest fix
    assert np.isfinite(s_x)
    before = nav.rejections()[0, 0]
    k_bad = (k // every + 1) * every  # the next camera sample
    for k in range(k + 1, k_bad + every + 1):  # up to the delivery of the bad sample
        nav.sensors.params[0, SP_CAM_B] = 10.0 * math.sqrt(s_x) if k == k_bad else 0.0
        nav.estimate(k * dt, x, u_m, params, work)
    nav.sensors.params[0, SP_CAM_B] = 0.0
    assert nav.rejections()[0, 0] == before + 1
    assert abs(nav.xh[0, 0]) < 3.0 * math.sqrt(s_x)
    for k in range(k + 1, k + 5 * every):
        nav.estimate(k * dt, x, u_m, params, work)
    assert nav.rejections()[0, 0] == before + 1  # the good fixes after it pass the gate


def test_priority_allocation_keeps_roll_pitch_direction() -> None:
    """An unreachable command (a roll-pitch moment beyond what the rotors can give at a low
    collective, with yaw) keeps the direction of the commanded roll-pitch moment: the rotors
    give the moments a positive multiple of it, yaw and thrust give way first."""
    from buoyland.plant.rotors import allocation_matrix

    cfg = Config()
    alloc = NonlinearAllocation.from_config(cfg, 3)
    nom = alloc.nominal
    fm = np.array(
        [
            [0.20, -0.12, 0.02, 1.0],  # roll-pitch reachable only with more thrust
            [0.60, 0.45, 0.05, 4.9],  # roll-pitch beyond the rotors: scaled along itself
            [0.05, 0.03, 0.20, 4.9],  # roll-pitch fits, yaw does not
        ]
    )
    u = np.zeros((3, 4))
    alloc.motor_inputs(fm, u)
    # rotor speeds back from the steady-state inputs (Eq. 7-111) and the moments they give
    k = nom.d * nom.tau / nom.eta_r3_jt
    om = (-1.0 + np.sqrt(1.0 + 4.0 * k * u / nom.km)) / (2.0 * k)
    got = (allocation_matrix(nom.b, nom.d, nom.arm) @ (om**2).T).T
    assert np.all(om <= nom.omega_max * (1 + 1e-9)) and np.all(om >= 0.0)
    for i in range(3):
        want = fm[i, :2] / np.linalg.norm(fm[i, :2])
        have = got[i, :2] / np.linalg.norm(got[i, :2])
        assert np.dot(want, have) > 1.0 - 1e-9, (i, want, have)
    np.testing.assert_allclose(got[0, :2], fm[0, :2], rtol=1e-9)  # kept whole
    np.testing.assert_allclose(got[2, :2], fm[2, :2], rtol=1e-9)
    assert 0.0 <= got[2, 2] < fm[2, 2]  # yaw gave way
    # with per-rotor clipping the first command loses its direction
    clip = NonlinearAllocation(nom, 3, "clip")
    clip.motor_inputs(fm, u)
    om_c = (-1.0 + np.sqrt(1.0 + 4.0 * k * u / nom.km)) / (2.0 * k)
    got_c = (allocation_matrix(nom.b, nom.d, nom.arm) @ (om_c**2).T).T
    assert np.dot(fm[1, :2], got_c[1, :2]) / np.linalg.norm(fm[1, :2]) / np.linalg.norm(
        got_c[1, :2]
    ) < 1.0 - 1e-6


def test_prioritized_mix_passes_a_command_that_fits() -> None:
    """A command inside the range comes back unchanged (to rounding)."""
    a = np.array([0.1, -0.1, 0.05, -0.05])
    y = np.array([0.02, 0.02, -0.02, -0.02])
    out = np.zeros(4)
    prioritized_mix(a, y, 0.5, 0.0, 1.0, out)
    np.testing.assert_allclose(out, 0.5 + a + y, atol=1e-15)
