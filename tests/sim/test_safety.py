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
from helpers import step_estimator

TILT_LIMIT_DEG = 25.0 + 5.0  # the commanded tilt limit plus the 5 deg margin


def _worst_starts() -> list[dict[str, Distribution]]:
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
    return batches


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["lin", "bks", "ibks", "hover"])
def test_worst_start_peak_tilt_under_30_deg(controller: str) -> None:
    """31 m, 2.5 m diagonal offset, worst initial yaw, estimators in the loop: the whole
    mission flies with a peak tilt under 25 + 5 deg and lands (issue 12)."""
    peaks, status = [], []
    for dists in _worst_starts():
        spec = CampaignSpec(samples=2, controllers=(controller,), estimator="ekf", seed=8,
                            chunk_size=2, distributions=dists)  # fmt: skip
        loop, _ = build_chunk(spec, Config(), controller, [0, 1])
        log = loop.run(log_every=0)
        peaks.extend(np.degrees(log.peak_tilt))
        status.extend(log.status)
    assert max(peaks) < TILT_LIMIT_DEG, peaks
    assert all(s not in (FLYING, 3, 4) for s in status), status


def _hover_navigator(altitude: float, seed: int) -> tuple:
    """A one-vehicle Navigator (default config) started at rest above the deck centre, with
    the arrays its ``estimate`` needs: (state, plant params, navigator, work, u_m, dt)."""
    from buoyland.estimation.navigation import Navigator
    from buoyland.plant.params import hover_state, pack_plant_params

    cfg = Config()
    x = hover_state(cfg, 0.0, 0.0, altitude)[None, :].copy()
    params = pack_plant_params(cfg, 1)
    nav = Navigator(cfg, 1, np.array([seed]), x)
    work = np.zeros((1, 6, x.shape[1]))
    return x, params, nav, work, np.zeros((1, 4)), 1.0 / cfg.simulation.control_rate_hz


def _rolling_navigator(amplitude: float, omega: float, seconds: float):
    """A Navigator fed a prescribed truth: 30 m above the deck centre, rolling as
    ``amplitude sin(omega t)``; returns the fixes (North, East) it fused and the navigator."""
    x, params, nav, work, u_m, dt = _hover_navigator(30.0, 3)
    fixes, last = [], -1.0
    for k in range(int(seconds / dt)):
        t = k * dt
        x[0, 6] = amplitude * math.sin(omega * t)
        x[0, 9] = amplitude * omega * math.cos(omega * t)
        step_estimator(nav, t, x, u_m, params, work)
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
    from buoyland.sensors.models import SP_CAM_B

    x, params, nav, work, u_m, dt = _hover_navigator(10.0, 5)
    every = nav.sensors.camera_every
    k, s_x = 0, math.nan
    for k in range(300):  # converge
        step_estimator(nav, k * dt, x, u_m, params, work)
        if np.isfinite(nav.log_row()[0, 3]):
            s_x = nav.log_row()[0, 3]  # the innovation variance of the latest fix
    assert np.isfinite(s_x)
    before = nav.rejections()[0, 0]
    k_bad = (k // every + 1) * every  # the next camera sample
    k_end = k_bad + every  # its delivery (the camera delay is one frame interval)
    for j in range(k + 1, k_end + 1):
        nav.sensors.params[0, SP_CAM_B] = 10.0 * math.sqrt(s_x) if j == k_bad else 0.0
        step_estimator(nav, j * dt, x, u_m, params, work)
    nav.sensors.params[0, SP_CAM_B] = 0.0
    assert nav.rejections()[0, 0] == before + 1
    assert abs(nav.xh[0, 0]) < 3.0 * math.sqrt(s_x)
    for j in range(k_end + 1, k_end + 5 * every):
        step_estimator(nav, j * dt, x, u_m, params, work)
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
    assert (
        np.dot(fm[1, :2], got_c[1, :2]) / np.linalg.norm(fm[1, :2]) / np.linalg.norm(got_c[1, :2])
        < 1.0 - 1e-6
    )


def test_prioritized_mix_passes_a_command_that_fits() -> None:
    """A command inside the range comes back unchanged (to rounding)."""
    a = np.array([0.1, -0.1, 0.05, -0.05])
    y = np.array([0.02, 0.02, -0.02, -0.02])
    out = np.zeros(4)
    prioritized_mix(a, y, 0.5, 0.0, 1.0, out)
    np.testing.assert_allclose(out, 0.5 + a + y, atol=1e-15)


def test_loss_statistics_count_every_lost_vehicle() -> None:
    """A synthetic runs table: 3 flips, 1 sea, 1 still flying and 95 touchdowns among 100
    runs. The loss rate is 5 % with the Wilson interval of 5/100 (2.15..11.2 %, the closed
    form), the observed share without a safe landing counts the one touchdown outside the
    limits too, and the combined risk is P_loss + (1 - P_loss) P_any."""
    import pyarrow as pa

    from buoyland.campaign import campaign_statistics

    rng = np.random.default_rng(1)
    rows = []
    for i in range(100):
        status = "landed"
        if i < 3:
            status = "flipped"
        elif i == 3:
            status = "sea"
        elif i == 4:
            status = "flying"
        touched = status in ("landed", "sea")
        r = {"sample": i, "controller": "bks", "status": status, "peak_tilt_deg": 10.0 + i / 10,
             "outcome": {"flipped": "crashed", "sea": "sea", "flying": "timed out"}.get(
                 status, "too fast" if i == 5 else "landed")}  # fmt: skip
        for key, mu, sd in (("PHITD_deg", 0, 0.5), ("TTATD_deg", 0, 0.5), ("XTD_m", 0, 0.05),
                            ("YTD_m", 0, 0.05), ("ZDTD_mps", 0.55, 0.15)):  # fmt: skip
            r[key] = float(rng.normal(mu, sd)) if touched and status == "landed" else math.nan
        rows.append(r)
    st = campaign_statistics(pa.Table.from_pylist(rows))["bks"]
    loss = st["loss"]
    assert loss["count"] == 5
    assert loss["by_kind"] == {"flip": 3, "divergence": 0, "sea": 1, "time-out": 1, "slid off": 0}
    assert loss["rate"] == pytest.approx(0.05)
    # Wilson interval of 5 of 100 at z = 1.96
    z, p, n = 1.96, 0.05, 100
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert loss["ci95"] == pytest.approx((c - h, c + h), rel=1e-12)
    assert loss["ci95"][0] == pytest.approx(0.0215, abs=1e-4)
    unsafe = st["unsafe"]
    assert unsafe["observed"] == pytest.approx(0.06)  # 5 lost + 1 too fast
    p_any = unsafe["fitted_exceedance_any"]
    assert 0.0 <= p_any < 1e-3
    assert unsafe["combined"] == pytest.approx(0.05 + 0.95 * p_any, rel=1e-12)
    assert unsafe["combined_upper95"] == pytest.approx((c + h) + (1 - (c + h)) * p_any)
    assert st["peak_tilt_deg"]["max"] == pytest.approx(19.9)


def test_zero_losses_still_bound_the_risk() -> None:
    """0 losses in 2000 runs: the rate is 0 but the upper 95 % bound is 1.9e-3 (Wilson), and
    the combined upper figure cannot be smaller than it."""
    from buoyland.campaign.core import loss_statistics

    rows = [{"status": "landed", "outcome": "landed", "peak_tilt_deg": 12.0}] * 2000
    out = loss_statistics(rows, {})
    assert out["loss"]["rate"] == 0.0
    assert out["loss"]["ci95"][1] == pytest.approx(1.92e-3, rel=1e-2)


def test_mission_reference_is_speed_and_acceleration_limited() -> None:
    """The reference leaves rest toward a 20 m vertical and a 3 m diagonal goal (the 30 m
    start): its speed never exceeds the limits, its velocity changes by at most a_max dt a
    step, and it arrives (within 1 cm, no overshoot beyond 1 cm) with no step anywhere."""
    from buoyland.mission.autoland import limited_reference

    dt, vmax, amax = 0.01, 1.5, 0.5
    pos, vel = np.zeros((1, 1)), np.zeros((1, 1))
    goal = np.array([[20.0]])
    speeds, xs = [], []
    for _ in range(3000):
        v_old = vel.copy()
        limited_reference(pos, vel, goal, vmax, amax, dt)
        assert abs(vel[0, 0] - v_old[0, 0]) <= amax * dt * (1 + 1e-12)
        speeds.append(abs(vel[0, 0]))
        xs.append(pos[0, 0])
    assert max(speeds) <= vmax * (1 + 1e-12)
    assert max(xs) < 20.0 + 0.01 and abs(xs[-1] - 20.0) < 0.01
    # a horizontal goal is approached along the straight line
    pos2, vel2 = np.zeros((1, 2)), np.zeros((1, 2))
    goal2 = np.array([[2.5, 2.5]])
    for _ in range(1000):
        limited_reference(pos2, vel2, goal2, 2.0, 1.0, dt)
        assert abs(pos2[0, 0] - pos2[0, 1]) < 1e-12
        assert np.hypot(*vel2[0]) <= 2.0 * (1 + 1e-12)
    np.testing.assert_allclose(pos2[0], goal2[0], atol=0.01)


def test_the_wilson_interval_stays_inside_0_and_1() -> None:
    """No loss in 20 missions: the Wilson 95 % interval's lower bound is 0 exactly (the
    formula's c - h is 0 in exact arithmetic; rounding gave -1.4e-17, printed in a report),
    and its upper bound 0.161 (z^2 / (n + z^2) = 3.84 / 23.84); all losses: the upper bound
    is 1 exactly."""
    from buoyland.campaign.core import wilson

    lo, hi = wilson(0, 20)
    assert lo == 0.0 and hi == pytest.approx(1.96**2 / (20 + 1.96**2), rel=1e-12)
    assert wilson(20, 20)[1] == 1.0
