"""The autoland mission (chapter 2): geometry, every mode transition, and flights."""

import math

import numpy as np
import pytest

import buoyland
from buoyland.config import Config, from_dict
from buoyland.control.base import NR, R_VFF, R_ZMODE
from buoyland.mission import search_altitude
from buoyland.mission.autoland import (
    LAND_INERTIAL,
    LAND_RELATIVE,
    OBSERVATION,
    SEARCH,
    TRACKING,
    Mission,
    MissionSettings,
)


def test_search_altitude_example_section_2_3():
    """Eq. 2-1/2-2 worked example: min FOV 60 deg, R_p = 10 m, P_e = 2 m give 17.3 m and 1.73 m."""
    h, dh = search_altitude(10.0, 2.0, 60.0)
    assert h == pytest.approx(17.32, abs=0.005)
    assert dh == pytest.approx(1.732, abs=0.0005)
    with pytest.raises(ValueError):
        search_altitude(10.0, 2.0, 180.0)


class _Sensors:
    """A stub camera and barometer the test drives frame by frame."""

    def __init__(self):
        self.camera = np.zeros((1, 4))
        self.camera_valid_step = -1
        self.baro = np.zeros(1)


class _Estimator:
    def __init__(self):
        self.sensors = _Sensors()


class Harness:
    """Drives a Mission's mode logic with chosen camera frames and vehicle states."""

    def __init__(self, **settings):
        self.m = Mission(Config(), MissionSettings(**settings))
        self.est = _Estimator()
        self.m.bind(self.est, 1)
        self.t = 0.0
        self.x = np.zeros((1, 12))
        self.out = np.zeros((1, NR))

    @property
    def mode(self):
        return int(self.m.mode[0])

    def frame(self, visible, deck=0.0, altitude=12.0, at_target=True):
        """One 10 Hz camera frame (10 control steps); the target below at the deck height."""
        an, ae = self.m.anchor
        self.x[0, :3] = (an, ae, -altitude) if at_target else (an + 3.0, ae, -altitude)
        for k in range(10):
            s = self.est.sensors
            s.camera_valid_step = 0 if k == 0 else -1
            s.camera[0] = (0.0, 0.0, altitude - deck, 1.0 if visible else 0.0)
            s.baro[0] = altitude
            self.m.references(self.t, self.x, self.out)
            self.t += 0.01


def test_search_to_tracking_after_acquisition():
    """Search leaves for tracking only after `acquire_frames` consecutive frames with the target."""
    h = Harness(acquire_frames=5)
    for _ in range(4):
        h.frame(True)
    assert h.mode == SEARCH
    h.frame(False)
    for _ in range(4):
        h.frame(True)
    assert h.mode == SEARCH  # the run was broken
    h.frame(True)
    assert h.mode == TRACKING


def test_target_leaving_the_view_in_tracking_returns_to_search():
    """Tracking: N consecutive frames without the target (Section 2-3) return to search."""
    h = Harness(acquire_frames=2, lost_frames=4)
    h.frame(True), h.frame(True)
    assert h.mode == TRACKING
    for _ in range(3):
        h.frame(False, at_target=False)
    assert h.mode == TRACKING  # not yet N
    h.frame(False, at_target=False)
    assert h.mode == SEARCH


def _to_observation(h):
    h.frame(True), h.frame(True)
    h.frame(True, altitude=5.0)  # aligned at the observation height above a 0 m deck
    assert h.mode == OBSERVATION


def test_target_lost_in_observation_returns_to_search():
    h = Harness(acquire_frames=2, lost_frames=3)
    _to_observation(h)
    for _ in range(3):
        h.frame(False, altitude=5.0)
    assert h.mode == SEARCH


@pytest.mark.slow
def test_no_permission_to_land_while_the_heave_estimator_is_unconverged():
    """Observation over a still deck (omega unobservable) gives no permission to land, however
    long; over a heaving deck the estimator converges and the land mode follows."""
    h = Harness(acquire_frames=2, max_observation=1e9)
    _to_observation(h)
    for _ in range(1500):  # 150 s
        h.frame(True, deck=0.0, altitude=5.0)
    assert h.mode == OBSERVATION and not h.m.forced[0]
    h2 = Harness(acquire_frames=2)
    _to_observation(h2)
    for k in range(1500):
        deck = 0.4 * math.sin(2 * math.pi * k * 0.1 / 8.0)
        h2.frame(True, deck=deck, altitude=5.0)
        if h2.mode != OBSERVATION:
            break
    assert h2.mode == LAND_INERTIAL
    assert h2.m.switches[0][-1][0] > 60.0  # after the 60 s spectral buffer


@pytest.mark.slow
def test_observation_ends_after_max_observation_as_a_forced_landing():
    """A deck the estimator cannot fit never converges; after max_observation the vehicle
    lands on the running estimate, and the run records the landing as forced."""
    h = Harness(acquire_frames=2, max_observation=90.0)
    _to_observation(h)
    t_obs = h.t
    while h.mode == OBSERVATION and h.t < 200.0:
        h.frame(True, deck=0.0, altitude=5.0)
    assert h.mode == LAND_INERTIAL and h.m.forced[0]
    assert h.t - t_obs == pytest.approx(90.0, abs=0.2)


@pytest.mark.slow
def test_land_modes_and_their_commands():
    """Land: inertial descent at the sink rate with K_z = 0 (Eq. 7-104/7-105), relative descent
    below the switch height with sink + platform rate (Eq. 7-107); no lost-target abort."""
    h = Harness(acquire_frames=2, lost_frames=2)
    _to_observation(h)
    for k in range(1500):
        h.frame(True, deck=0.4 * math.sin(2 * math.pi * k * 0.1 / 8.0), altitude=5.0)
        if h.mode != OBSERVATION:
            break
    assert h.mode == LAND_INERTIAL
    assert h.out[0, R_ZMODE] == 0.0 and h.out[0, R_VFF + 2] == pytest.approx(0.5)
    for _ in range(5):
        h.frame(False, altitude=4.0)  # target out of view: no abort in land mode
    assert h.mode == LAND_INERTIAL
    h.frame(True, altitude=1.0)
    assert h.mode == LAND_RELATIVE
    z_dot = h.m.heave_estimate(0)["z_dot"]
    assert h.out[0, R_VFF + 2] == pytest.approx(0.5 - z_dot)


@pytest.fixture(scope="module")
def flights():
    sea = from_dict(
        Config, {"environment": {"platform": {"waves": [{"amplitude": 0.4, "period": 8.0}]}}}
    )
    return {(c, e): buoyland.simulate("mission", c, config=sea, estimator=e, seed=2)
            for c in ("lin", "bks", "ibks", "hover") for e in ("perfect", "ekf")}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["lin", "bks", "ibks", "hover"])
@pytest.mark.parametrize("estimator", ["perfect", "ekf"])
def test_nominal_mission_lands(flights, controller, estimator):
    """Issue requirement: the nominal mission lands with every controller, with perfect state
    knowledge and with the estimators: ZDTD within 0.15 m/s of 0.5, |XTD| and |YTD| under 0.1 m,
    attitude at touchdown within 3 deg. The modes follow the chapter 2 sequence; a target
    acquired at the edge of the view may be lost once and found again (the designed
    tracking -> search -> tracking of Fig. 2-1: the hover loop, which lags its rate-limited
    reference by about 0.6 m, does so once with the estimators), never after observation."""
    r = flights[(controller, estimator)]
    f = r.summary["figures"]
    assert r.summary["outcome"] == "landed"
    assert abs(f["ZDTD_mps"] - 0.5) < 0.15
    assert abs(f["XTD_m"]) < 0.1 and abs(f["YTD_m"]) < 0.1
    assert abs(f["PHITD_deg"]) < 3 and abs(f["TTATD_deg"]) < 3
    modes = [m["mode"] for m in f["mode_switches"]]
    reacquired = 0
    while modes[:4] == ["search", "tracking", "search", "tracking"]:
        modes = modes[2:]
        reacquired += 1
    assert reacquired <= 1
    assert modes == [
        "search", "tracking", "observation", "land_inertial", "land_relative",
    ]  # fmt: skip


@pytest.mark.slow
def test_relative_descent_follows_the_platform(flights):
    """Perfect state knowledge: over the last 2 s before touchdown the sink rate relative to the
    heaving deck stays within 0.2 m/s of 0.5 (Eq. 7-106/7-107)."""
    r = flights[("ibks", "perfect")]
    ts = r.timeseries
    td = r.summary["figures"]["touchdown_time_s"]
    rel = -np.gradient(ts["altitude"] - ts["platform_height"], ts["t"])
    window = (ts["t"] >= td - 2.0) & (ts["t"] <= td - 0.05)
    assert np.abs(rel[window] - 0.5).max() < 0.2
    deck_rate = np.gradient(ts["platform_height"], ts["t"])
    assert np.abs(deck_rate[window]).max() > 0.05  # the deck really moves meanwhile


@pytest.mark.slow
def test_drifted_platform_is_found_and_landed_on():
    """The platform 2 m from its anchor (within the drift radius): the vehicle navigates to the
    anchor, finds the platform with the camera and lands on it (XTD, YTD relative to the
    platform, not the anchor)."""
    import dataclasses

    sea = from_dict(
        Config, {"environment": {"platform": {"waves": [{"amplitude": 0.3, "period": 9.0}]}}}
    )
    from buoyland.mission import autoland as mission_mod

    class Drifted(mission_mod.Mission):
        def __init__(self, cfg):
            super().__init__(cfg, dataclasses.replace(MissionSettings(), drift=(1.6, -1.2)))

    mission_mod_orig = mission_mod.Mission
    mission_mod.Mission = Drifted
    try:
        r = buoyland.simulate("mission", "ibks", config=sea, estimator="ekf", seed=4)
    finally:
        mission_mod.Mission = mission_mod_orig
    f = r.summary["figures"]
    assert r.summary["outcome"] == "landed"
    assert abs(f["XTD_m"]) < 0.1 and abs(f["YTD_m"]) < 0.1


def test_search_flies_a_coverage_spiral_while_nothing_is_in_view():
    """Search: once at the anchor with nothing in view, the goal of the references moves out
    along a square spiral around it (coverage), at the search altitude of Eq. 2-1/2-2."""
    h = Harness()
    an, ae = h.m.anchor
    points = []
    for _ in range(6):
        g = h.m.goal[0]
        h.x[0, :3] = (g[0], g[1], -12.0) if points else (an, ae, -12.0)
        for k in range(10):
            h.est.sensors.camera_valid_step = 0 if k == 0 else -1
            h.est.sensors.camera[0, 3] = 0.0
            h.m.references(h.t, h.x, h.out)
            h.t += 0.01
        points.append((round(h.m.goal[0, 0] - an, 3), round(h.m.goal[0, 1] - ae, 3)))
    assert len(set(points)) >= 5  # a new waypoint each time the last one is reached
    radii = [math.hypot(*p) for p in points]
    assert radii[-1] > radii[1] > 0  # spiralling outwards
    assert h.m.goal[0, 2] == pytest.approx(-h.m.search_height)  # over a deck at 0 m
    assert h.m.search_height == pytest.approx(sum(search_altitude(4.0, 4.0, 60.0)))


def _group_deck(t: float) -> tuple[float, float]:
    """A wave group: 0.5 m at 8 s and 0.5 m at 9 s (a 72 s beat), its height and rate."""
    w1, w2 = 2 * math.pi / 8, 2 * math.pi / 9
    z = 0.5 * math.cos(w1 * t) + 0.5 * math.cos(w2 * t + 1.0)
    return z, -0.5 * w1 * math.sin(w1 * t) - 0.5 * w2 * math.sin(w2 * t + 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("rate, accel, kind", [(0.3, 0.5, "quiescent"), (0.01, 0.01, "best")])
def test_the_lull_rule_holds_over_the_deck_until_it_predicts_a_lull(rate, accel, kind) -> None:
    """``deck_strategy = "lull"``: at relative_height the vehicle holds, its sink
    command following the deck (``-z_dot + 0.5 (height - 2 m)``), until the component filter
    predicts the deck's rate and acceleration inside the limits with 0.8 over the touchdown
    window; then the relative descent of Eq. 7-107 (``sink - z_dot``). On the wave group with
    0.3 m/s and 0.5 m/s^2 it commits on a predicted lull (the probability recorded is at
    least 0.8, and the true deck rate there is under 0.5 m/s); with limits of 0.01 no lull
    comes, and after ``lull_wait`` (20 s here) it takes the best window, recorded as such."""
    h = Harness(acquire_frames=2, deck_strategy="lull",
                lull_rate_limit=rate, lull_accel_limit=accel, lull_wait=20.0)  # fmt: skip
    _to_observation(h)
    while h.mode == OBSERVATION and h.t < 120.0:
        h.frame(True, deck=_group_deck(h.t)[0], altitude=5.0)
    assert h.mode == LAND_INERTIAL and not h.m.forced[0]  # the component filter's readiness
    deck = _group_deck(h.t)[0]
    h.frame(True, deck=deck, altitude=deck + 1.9)
    assert h.mode == LAND_RELATIVE
    t_hold, held = h.t, 0
    while not h.m.committed[0] and h.t < t_hold + 60.0:
        deck, rate = _group_deck(h.t)
        h.frame(True, deck=deck, altitude=deck + 2.0)
        if not h.m.committed[0]:
            z_dot = h.m.ar.z_dot[0]
            height = 2.0 - (h.m.ar.z[0] - deck)
            assert h.out[0, R_VFF + 2] == pytest.approx(-z_dot + 0.5 * (height - 2.0), abs=1e-9)
            held += 1
    assert h.m.committed[0] and held > 0
    summary = h.m.summarize({}, {}, 0)
    assert summary["landing_window"] == kind
    assert summary["lull_hold_s"] == pytest.approx(h.m.t_commit[0] - h.m.t_hold[0])
    if kind == "quiescent":
        assert summary["lull_probability"] >= 0.8
        assert abs(_group_deck(h.t)[1]) < 0.5
    else:
        assert summary["lull_hold_s"] >= 20.0 - 0.1
    h.frame(True, deck=deck, altitude=deck + 2.0)  # committed: the relative descent
    assert h.out[0, R_VFF + 2] == pytest.approx(0.5 - h.m.ar.z_dot[0], abs=1e-9)


def test_the_deck_strategy_is_one_choice_and_the_old_switches_are_refused() -> None:
    """The deck model and the landing rule are one choice, ``mission.deck_strategy``: each
    strategy builds its model and rule, and the retired ``heave_model`` and ``landing_rule``
    keys are refused naming the new one."""
    from buoyland.config import ConfigError

    expect = {"thesis": ("oscillator", "permission"), "ar": ("ar", "permission"),
              "components": ("components", "permission"),
              "lull": ("components", "lull")}  # fmt: skip
    for strategy, (model, rule) in expect.items():
        cfg = from_dict(Config, {"mission": {"deck_strategy": strategy}})
        s = MissionSettings.from_config(cfg)
        assert (s.heave_model, s.landing_rule) == (model, rule)
    for key in ("heave_model", "landing_rule"):
        with pytest.raises(ConfigError, match=rf"mission.{key}.*mission.deck_strategy"):
            from_dict(Config, {"mission": {key: "lull"}})


def test_a_deck_lead_needs_the_component_filter() -> None:
    """``deck_lead`` is a forecast of the component filter: with any other strategy a lead
    is refused, naming the field and the rule; without one every strategy is accepted."""
    from buoyland.config import ConfigError

    with pytest.raises(ConfigError, match="mission.deck_lead.*components"):
        from_dict(Config, {"mission": {"deck_lead": 0.1, "deck_strategy": "ar"}})
    for strategy in ("thesis", "ar", "components", "lull"):
        from_dict(Config, {"mission": {"deck_strategy": strategy}})
    for strategy in ("components", "lull"):
        cfg = from_dict(Config, {"mission": {"deck_strategy": strategy, "deck_lead": 0.1}})
        assert cfg.mission.deck_lead == 0.1


def test_the_shipped_deck_lead_file_loads_and_builds_its_filter() -> None:
    """``docs/configs/deck-lead.toml`` (the pairing of docs/design.md, "A lead for the
    descent") is a valid parameter file whose mission runs the component filter with a
    two-frame lead and the deck measured at the image's time."""
    from pathlib import Path

    from buoyland.config import load_config
    from buoyland.estimation.deck.kalman import SpectralDeckBank

    cfg = load_config(Path(__file__).parents[2] / "docs" / "configs" / "deck-lead.toml")
    m = Mission(cfg, MissionSettings.from_config(cfg))
    m.bind(_Estimator(), 1)
    assert isinstance(m.ar, SpectralDeckBank) and m.ar.lead_frames == 2
    assert m.s.deck_measurement == "validity"


@pytest.mark.slow
def test_the_relative_descent_follows_the_deck_lead_ahead() -> None:
    """With ``deck_lead = 0.3`` the relative descent of Eq. 7-107 (``sink - z_dot``) takes the
    component filter's rate forecast three frames after its estimate of the deck now, not the
    estimate: equal to the bank's own forecast (1e-12), and different from the estimate on the
    wave group (by more than 1 cm/s at some frame)."""
    h = Harness(acquire_frames=2, deck_strategy="components", deck_lead=0.3)
    _to_observation(h)
    while h.mode == OBSERVATION and h.t < 120.0:
        h.frame(True, deck=_group_deck(h.t)[0], altitude=5.0)
    assert h.mode == LAND_INERTIAL
    deck = _group_deck(h.t)[0]
    h.frame(True, deck=deck, altitude=deck + 1.9)
    assert h.mode == LAND_RELATIVE
    apart = 0.0
    for _ in range(20):
        deck = _group_deck(h.t)[0]
        h.frame(True, deck=deck, altitude=deck + 1.5)
        bank = h.m.ar
        ahead = bank.forecast(0, 1 + 3)[0][-1, 1]  # frames after the last: 1 is z_dot's own
        assert bank.z_dot_ahead[0] == pytest.approx(ahead, rel=1e-12, abs=1e-15)
        assert h.out[0, R_VFF + 2] == pytest.approx(0.5 - bank.z_dot_ahead[0], abs=1e-9)
        apart = max(apart, abs(bank.z_dot_ahead[0] - bank.z_dot[0]))
    assert apart > 0.01


@pytest.mark.slow
def test_the_lull_rule_lands_on_a_calm_deck_after_lull_wait() -> None:
    """A deck that does not move gives the component filter no wave component, so it is
    never ready and forecasts nothing; the lull rule must not hold for ever: after
    ``lull_wait`` (10 s here) the vehicle commits to the relative descent, recorded as
    ``unassessed`` without a probability. (Found on review: it held to the time-out.)"""
    h = Harness(acquire_frames=2, deck_strategy="lull",
                lull_wait=10.0, max_observation=40.0)  # fmt: skip
    _to_observation(h)
    while h.mode == OBSERVATION and h.t < 120.0:
        h.frame(True, deck=0.0, altitude=5.0)
    assert h.mode == LAND_INERTIAL and not h.m.ar.ready[0]
    h.frame(True, deck=0.0, altitude=1.9)
    assert h.mode == LAND_RELATIVE
    t_hold = h.t
    while not h.m.committed[0] and h.t < t_hold + 30.0:
        h.frame(True, deck=0.0, altitude=2.0)
    summary = h.m.summarize({}, {}, 0)
    assert summary["landing_window"] == "unassessed" and summary["lull_probability"] is None
    assert summary["lull_hold_s"] == pytest.approx(10.0, abs=0.15)


class _Tilt:
    """A stub deck-attitude bank whose level probability the test sets."""

    def __init__(self) -> None:
        self.taken = np.zeros(1, dtype=np.int64)
        self.p = 0.0
        self.asked: list[tuple[float, float, float]] = []

    def level_probability(self, k, start, end, limit):
        self.asked.append((start, end, limit))
        return self.p

    def level_probabilities(self, ks, start, end, limit):
        return np.array([self.level_probability(int(k), float(a), float(b), limit)
                         for k, a, b in zip(ks, start, end, strict=True)])  # fmt: skip


def _at_the_gate(wait: float) -> tuple[Harness, _Tilt]:
    """A vehicle committed on a calm deck (as the test above) with a gate at 0.4 m."""
    from buoyland.mission.modes import S_GATE_H

    h = Harness(acquire_frames=2, deck_strategy="lull", lull_wait=10.0, max_observation=40.0,
                deck_gate_height=0.4, deck_gate_wait=wait, deck_gate_probability=0.7,
                deck_gate_tilt_deg=6.0, deck_gate_window=0.3)  # fmt: skip
    tilt = _Tilt()
    h.m.tilt = tilt  # the gate needs the deck's attitude: the stub stands for the telemetry's
    h.m._settings[S_GATE_H] = 0.4
    _to_observation(h)
    while h.mode == OBSERVATION and h.t < 120.0:
        h.frame(True, deck=0.0, altitude=5.0)
    h.frame(True, deck=0.0, altitude=1.9)
    while not h.m.committed[0] and h.t < 100.0:
        h.frame(True, deck=0.0, altitude=2.0)
    assert h.mode == LAND_RELATIVE and h.m.committed[0]
    return h, tilt


@pytest.mark.slow
def test_the_gate_holds_a_committed_vehicle_until_the_deck_is_level() -> None:
    """``deck_gate_height``: the committed vehicle sinks at ``sink_rate`` (0.5 m/s here)
    until 1/s times its height over the gate is less, so it slows into the gate (0.2 m/s at
    0.6 m) and holds there; only within 5 cm of it the deck's tilt forecast is asked, over
    the last descent's window (0.42 m at 0.5 m/s: touchdown 0.84 s ahead, +-0.3 s, 6 deg);
    under 0.7 it holds (0.02 m/s at 0.42 m), at 0.7 or more it is cleared and sinks at
    ``sink_rate`` again, but never in a frame without the target, and after ``lost_frames``
    without it the vehicle climbs back toward ``relative_height``; the hold is recorded
    from the commit to the clearing."""
    h, tilt = _at_the_gate(wait=20.0)
    t_commit = h.m.t_commit[0]
    h.frame(True, deck=0.0, altitude=1.0)
    assert h.out[0, R_VFF + 2] == pytest.approx(0.5 - h.m.ar.z_dot[0], abs=1e-9)
    h.frame(True, deck=0.0, altitude=0.6)
    assert h.out[0, R_VFF + 2] == pytest.approx(0.2 - h.m.ar.z_dot[0], abs=1e-9)
    assert not tilt.asked  # above the gate: no decision yet
    tilt.p = 0.5
    for _ in range(3):
        tilt.taken[0] = h.m.step  # a packet at the frame: its age 0
        h.frame(True, deck=0.0, altitude=0.42)
        assert h.out[0, R_VFF + 2] == pytest.approx(0.02 - h.m.ar.z_dot[0], abs=1e-9)
    start, end, limit = tilt.asked[-1]
    assert (start, end) == pytest.approx((0.84 - 0.3, 0.84 + 0.3), abs=1e-6)  # 0.42 m
    assert limit == pytest.approx(math.radians(6.0))
    assert not h.m.cleared[0]
    tilt.p = 0.75  # a window, but the target is lost: no clearing; from lost_frames (10) on,
    for _ in range(10):  # back up toward relative_height (2 m here), 1/s times the error
        h.frame(False, deck=0.0, altitude=0.42)
        assert not h.m.cleared[0]
    assert h.out[0, R_VFF + 2] == pytest.approx(-1.58 - h.m.ar.z_dot[0], abs=1e-9)
    h.frame(True, deck=0.0, altitude=0.42)  # seen again: cleared
    assert h.m.cleared[0] and not h.m.gate_forced[0]
    h.frame(True, deck=0.0, altitude=0.4)
    assert h.out[0, R_VFF + 2] == pytest.approx(0.5 - h.m.ar.z_dot[0], abs=1e-9)
    summary = h.m.summarize({}, {}, 0)
    assert summary["gate_hold_s"] == pytest.approx(h.m.t_clear[0] - t_commit)
    assert summary["gate_forced"] is False


@pytest.mark.slow
def test_the_gate_takes_a_window_under_a_falling_bar_after_its_wait() -> None:
    """A deck never level enough (0.69 at first, then 0.1, never 0.7): after
    ``deck_gate_wait`` (3 s here) from the commit the bar falls from 0.7 to 0 over 3 s more,
    and the vehicle is cleared at the first window above it, recorded as forced: 0.3 from
    4.5 s, under the bar (0.35) until 4.71 s. A bar at the best seen (0.69, an early peak)
    held such vehicles to twice the wait in trials."""
    h, tilt = _at_the_gate(wait=3.0)
    t_commit = h.m.t_commit[0]
    while not h.m.cleared[0] and h.t < t_commit + 10.0:
        waited = h.t - t_commit
        tilt.p = 0.69 if waited < 1.0 else 0.3 if waited >= 4.5 else 0.1
        h.frame(True, deck=0.0, altitude=0.42)
    assert h.m.gate_forced[0] and h.m.gate_p[0] == 0.3
    assert h.m.t_clear[0] - t_commit == pytest.approx(3.0 + 3.0 * (1 - 0.3 / 0.7), abs=0.11)
    summary = h.m.summarize({}, {}, 0)
    assert summary["gate_forced"] is True and summary["gate_probability"] == 0.3


@pytest.mark.slow
def test_a_gate_with_no_window_lets_the_vehicle_down_at_twice_its_wait() -> None:
    """A deck whose probability stays 0: the bar reaches 0 at twice the wait (6 s), and the
    vehicle is cleared then, forced."""
    h, tilt = _at_the_gate(wait=3.0)
    t_commit = h.m.t_commit[0]
    tilt.p = 0.0
    while not h.m.cleared[0] and h.t < t_commit + 10.0:
        h.frame(True, deck=0.0, altitude=0.42)
    assert h.m.gate_forced[0] and h.m.gate_p[0] == 0.0
    assert h.m.t_clear[0] - t_commit == pytest.approx(6.0, abs=0.11)  # one 10 Hz frame
