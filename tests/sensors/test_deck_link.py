"""The buoy's telemetry link: its rate, delay, losses and noise, against the deck's truth."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from buoyland.config import Config, DeckLink, DeckMotion, Wave
from buoyland.config.presets import preset_config
from buoyland.plant.environment import platform_height
from buoyland.plant.params import pack_plant_params
from buoyland.sensors.deck_link import DeckLinkSensor, deck_angles


def _rolling_deck(direction_deg: float = 30.0) -> tuple[Config, np.ndarray]:
    cfg = preset_config("sea")
    env = cfg.environment
    plat = dataclasses.replace(
        env.platform,
        waves=(Wave(amplitude=0.5, period=4.0, phase_deg=0.0),),
        motion=DeckMotion(model="slope", wave_direction_deg=direction_deg),
    )
    cfg = dataclasses.replace(cfg, environment=dataclasses.replace(env, platform=plat))
    return cfg, pack_plant_params(cfg)[0]


def test_angles_follow_the_wave_direction() -> None:
    """A long-crested sea tilts the deck along its direction: tan(about East) / tan(about
    North) = tan(direction), here 30 deg, to rounding (1e-9)."""
    _, p = _rolling_deck(30.0)
    out = np.zeros((1, 2))
    deck_angles(p[None, :], 0.7, out)
    assert abs(out[0, 0]) > 1e-3
    ratio = math.tan(out[0, 1]) / math.tan(out[0, 0])
    assert ratio == pytest.approx(math.tan(math.radians(30)), rel=1e-9)


def test_rate_delay_losses_and_noise() -> None:
    """Packets every 0.1 s, each 0.1 s old on arrival; about 5 % lost (2000 packets x 50
    vehicles: the share within 4 standard errors, 0.4 %); the angles' error has the declared
    0.2 deg standard deviation within 3 % (4 standard errors of a spread from 95,000 draws),
    the heave's (the deck's height, Eq. 3-55, at the packet's time) its 2 cm within 4 %
    (47,500 draws)."""
    cfg, p = _rolling_deck()
    n = 50
    link = DeckLinkSensor(cfg, n, np.arange(n) + 11, np.arange(n))
    params = np.tile(p, (n, 1))
    dt = 1.0 / cfg.simulation.control_rate_hz
    errors, heave_errors, lost, arrivals = [], [], 0, []
    truth = np.zeros((n, 2))
    for step in range(20000):
        link.measure(params, step * dt, step)
        if not link.fresh:
            continue
        arrivals.append(step)
        assert link.taken_step == step - 10  # 0.1 s at 100 Hz
        deck_angles(params, link.taken_step * dt, truth)
        ok = link.arrived
        lost += int((~ok).sum())
        errors.append((link.angles[ok] - truth[ok]).ravel())
        heave = platform_height(link.taken_step * dt, params)
        heave_errors.append(link.heave[ok] - heave[ok])
    assert np.all(np.diff(arrivals) == 10)
    share = lost / (len(arrivals) * n)
    assert abs(share - 0.05) < 4 * math.sqrt(0.05 * 0.95 / (len(arrivals) * n))
    spread = math.degrees(float(np.std(np.concatenate(errors))))
    assert spread == pytest.approx(0.2, rel=0.03)
    assert link.has_heave
    assert float(np.std(np.concatenate(heave_errors))) == pytest.approx(0.02, rel=0.04)


def test_a_vehicle_alone_gets_its_batch_packets() -> None:
    """The noise and losses are keyed by vehicle, not batch position: vehicle 7 alone gets
    the packets it gets in a batch of 10, to the bit."""
    cfg, p = _rolling_deck()
    seeds, ids = np.arange(10) + 3, np.arange(10)
    batch = DeckLinkSensor(cfg, 10, seeds, ids)
    alone = DeckLinkSensor(cfg, 1, seeds[7:8], ids[7:8])
    dt = 0.01
    for step in range(300):
        batch.measure(np.tile(p, (10, 1)), step * dt, step)
        alone.measure(p[None, :], step * dt, step)
        if batch.fresh:
            assert np.array_equal(batch.angles[7], alone.angles[0])
            assert batch.heave[7] == alone.heave[0]
            assert batch.arrived[7] == alone.arrived[0]


def test_no_link_declared_by_default() -> None:
    """The thesis's vehicle learns nothing of the deck's attitude."""
    assert Config().sensors.deck_link == DeckLink()
    assert Config().sensors.deck_link.model == "none"
