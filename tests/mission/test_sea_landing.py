"""Landing in the sea world: the sea preset flies with no config, judged against the deck."""

from __future__ import annotations

import math

import pytest

import buoyland
from buoyland.sim.api import mission_outcome


def test_the_sea_world_lands_level_with_the_deck() -> None:
    """`simulate --world sea` at Beaufort 4 flies the sea preset (the deck's state from the
    buoy's telemetry, the window, the gate and the matching) with no config: four seeds, each
    stays on its feet (no bounce, tip-over or slide), under 1.0 m/s of relative sink, over a
    sea of the Beaufort-4 wind (H_s 0.74-1.53 m), and within 0.3 m of the deck's centre (the band
    holds the position: the override without it tipped vehicles over the edge from 0.6 m);
    at most one is 10 deg or more from the deck's normal (the campaign's rate is 2.6-3.7 %,
    docs/results.md: two of four would happen with a probability of about 0.8 %), and none is
    farther from it than the band's 4 deg beyond what a level vehicle would be, plus 1 deg
    (the attitude loop's lag): the band's centre is the deck's forecast, and a forecast no
    worse than "level" keeps the vehicle there. (Without the gate all four were within
    max(deck, band) + 1 deg; with it, three of the four take the best window after the
    gate's wait on a rocking deck, and seed 2 meets a 6.1 deg deck at 8.2 deg.)"""
    runs = buoyland.simulate_batch("mission", "ibks", seeds=[1, 2, 3, 4], world="sea")
    tilts = []
    for r in runs:
        s, f = r.summary, r.summary["figures"]
        assert r.config.preset == "sea"
        assert r.config.mission.deck_strategy == "deck-state"
        assert s["outcome"] in ("landed", "tipped"), s["outcome"]  # tipped: over 10 deg
        assert f["ZDTD_rel_mps"] < 1.0
        assert 0.74 <= s["drawn_conditions"]["sea_hs_m"] <= 1.53
        assert math.hypot(f["XTD_m"], f["YTD_m"]) < 0.3
        assert f["landing_window"] in ("quiescent", "best", "none")
        if f["landing_window"] != "none":  # committed: down to the gate, held, then cleared
            # from relative_height (1 m) to within 5 cm of the 0.6 m gate, 0.35 m at no more
            # than sink_rate (0.35 m/s): at least 1 s before any decision
            assert f["gate_hold_s"] >= 1.0
        deck = math.degrees(math.atan(math.hypot(math.tan(math.radians(f["deck_roll_deg"])),
                                                 math.tan(math.radians(f["deck_pitch_deg"])))))
        band = r.config.mission.deck_match_band_deg
        assert f["tilt_from_deck_deg"] <= deck + band + 1.0
        tilts.append(f["tilt_from_deck_deg"])
    assert sum(t >= 10.0 for t in tilts) <= 1


def test_the_sea_world_is_the_missions_own() -> None:
    with pytest.raises(ValueError, match="world 'sea' is a world of the mission"):
        buoyland.simulate("preliminary", world="sea")
    with pytest.raises(ValueError, match="world: must be"):
        buoyland.simulate("mission", world="ocean")


def test_tipping_is_judged_against_the_deck() -> None:
    """A vehicle level with a deck tilted 12 deg is 12 deg from the level and 0.5 deg from the
    deck: landed, not tipped (Section 8-6's 10 deg, relative to a moving deck); on a deck
    that does not tilt the thesis's absolute angles stay the rule."""
    base = {"TTATD_deg": 0.0, "XTD_m": 0.0, "YTD_m": 0.0, "ZDTD_mps": 0.5}
    rolling = {**base, "PHITD_deg": 12.0, "PHITD_rel_deg": 0.5, "TTATD_rel_deg": 0.0}
    assert mission_outcome(1, rolling) == "landed"
    assert mission_outcome(1, {**base, "PHITD_deg": 12.0}) == "tipped"
    assert mission_outcome(1, {**rolling, "PHITD_rel_deg": 11.0}) == "tipped"


def test_every_beaufort_level_draws_a_valid_sea() -> None:
    """A calm (Beaufort 0: wind under 0.2 m/s at 10 m) draws a Pierson-Moskowitz height of
    1e-11 m, which no config takes: it is no sea at all; Beaufort 1 draws a real one."""
    from buoyland.config import Config
    from buoyland.mission.conditions import draw_sea_world

    calm, drawn = draw_sea_world(Config(), seed=3, level=0)
    assert calm.environment.sea.spectrum == "none" and drawn["sea_hs_m"] == 0.0
    for level in range(1, 7):
        cfg, drawn = draw_sea_world(Config(), seed=3, level=level)
        assert cfg.environment.sea.spectrum == "jonswap"
        assert cfg.environment.sea.significant_height == drawn["sea_hs_m"] > 1e-3


def test_a_touchdown_before_the_commit_is_no_window() -> None:
    """The mission goes on deciding for a vehicle on its feet: a commit after the touchdown
    (a deck that heaved up into the hold) is recorded as no window ('none'), its hold as the
    time until the touchdown; a commit before it keeps its kind and probability."""
    from buoyland.config.presets import preset_config
    from buoyland.mission.autoland import LULL_BEST, Mission

    mission = Mission(preset_config("sea"))
    mission.bind(None, 2)
    mission.t_hold[:] = 40.0
    mission.t_commit[:] = 70.0
    mission.lull_kind[:], mission.lull_p[:] = LULL_BEST, 0.3
    kind, p = mission.window(0, touchdown=65.0)
    assert kind == "none" and math.isnan(p)
    assert mission.lull_hold(0, touchdown=65.0) == 25.0
    assert mission.window(1, touchdown=72.0) == ("best", 0.3)
    assert mission.lull_hold(1, touchdown=72.0) == 30.0


@pytest.mark.slow
def test_a_sea_world_vehicle_alone_is_the_same_in_a_batch() -> None:
    """The sea world's per-vehicle work beside the compiled stages (the tilt forecast's
    means read for all matched vehicles at once, the component filters identified on
    demand, the banks dropping the vehicles that ended): Beaufort-4 IBKS samples 3 and 4
    flown in one chunk of four (samples 2-5) and each alone give the same row to the bit:
    touchdown criteria, outcome, gate and lull records. A vehicle that ends first in the
    chunk is among them (their touchdown times differ)."""
    from buoyland.campaign import CampaignSpec
    from buoyland.campaign.core import run_chunk
    from buoyland.config import Config, to_dict

    spec = CampaignSpec(samples=6, controllers=("ibks",), estimator="ekf", seed=0,
                        sea_state=4, world="sea").as_dict()  # fmt: skip
    base = to_dict(Config())
    batch = {r["sample"]: r for r in run_chunk(spec, base, "ibks", [2, 3, 4, 5], threads=1)}
    times = sorted(r["touchdown_time_s"] for r in batch.values())
    assert times[0] < times[-1] - 1.0  # the chunk's vehicles end apart
    for i in (3, 4):
        (alone,) = run_chunk(spec, base, "ibks", [i], threads=1)
        for key, value in alone.items():
            if key == "chunk_wall_s":
                continue
            other = batch[i][key]
            same = (value == other) or (isinstance(value, float) and math.isnan(value)
                                        and math.isnan(other))  # fmt: skip
            assert same, (i, key, value, other)
