"""The deck's attitude forecast against persistence, and the filter's consistency.

    python benchmarks/deck_attitude.py [--seas 200] [--sea-state 4] [--spectrum jonswap|pm]
                                       [--natural-period 1.5] [--damping 0.15] [--seed 0]
                                       [--predictor direct|components] [--no-heave]
                                       [--start 60]

The sea world's seas (sample by sample as a campaign draws them, at the Beaufort level), the
deck's true tilt about North and East and its heave at 10 Hz, sent over the default telemetry
link (0.2 deg and 2 cm of noise, 0.1 s delay, 5 % lost packets,
:class:`buoyland.config.DeckLink`) into the mission's
:class:`~buoyland.estimation.deck.attitude.DeckAttitudeBank` (``--predictor``: its direct
regression, from the angles and the heave or, with ``--no-heave``, the angles alone; or the
component filter). Once each filter is identified, every second from ``--start`` (60 s: a
vehicle reaches the gate 90-110 s into its mission, and a forecast is judged on the record it
would have): the forecast of both angles 1 s and 2 s after now (the packet's age plus the
lead) against the truth then, beside persistence (the last packet's angles); the RMS over
seas, axes and instants, and the squared error over the forecast's own variance (1 where its
spread is right). Consistency of the component filter: the NIS of every packet (1 dof) and the
NEES of the filtered angle against the truth at the packet's time (1 dof), their means over
all seas with the 95 % interval of such a mean.

``--spectrum pm --natural-period 2 --damping 0.1`` flies seas the settings were not chosen on
(the defaults, JONSWAP and the default buoy, are those they were).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
from scipy.stats import chi2

from buoyland.campaign.core import _sample_config, sample_conditions
from buoyland.campaign.definition import sea_state_distributions, sea_world_config
from buoyland.config import Config, DeckLink
from buoyland.estimation.deck.attitude import TILT_PREDICTORS, DeckAttitudeBank
from buoyland.plant.params import pack_plant_params
from buoyland.sensors.deck_link import deck_state


def seas(n: int, level: int, seed: int, spectrum: str, period: float, damping: float
         ) -> np.ndarray:  # fmt: skip
    """The plant rows of ``n`` sea-world samples."""
    dists = sea_state_distributions(level, "sea")
    rows = []
    for i in range(n):
        cfg = sea_world_config(_sample_config(Config(), sample_conditions(seed, i, dists), {}),
                               seed, i)  # fmt: skip
        env = cfg.environment
        sea = dataclasses.replace(env.sea, spectrum=spectrum) if env.sea.spectrum != "none" \
            else env.sea  # fmt: skip
        motion = dataclasses.replace(env.platform.motion, natural_period=period, damping=damping)
        plat = dataclasses.replace(env.platform, motion=motion)
        cfg = dataclasses.replace(cfg, environment=dataclasses.replace(env, sea=sea,
                                                                       platform=plat))
        rows.append(pack_plant_params(cfg))
    return np.vstack(rows)


def evaluate(n_seas: int = 200, level: int = 4, seed: int = 0, spectrum: str = "jonswap",
             natural_period: float = 1.5, damping: float = 0.15, duration: float = 150.0,
             leads: tuple[float, ...] = (1.0, 2.0), predictor: str = "direct",
             start: float = 60.0, with_heave: bool = True) -> dict:  # fmt: skip
    """The forecast errors and consistency figures of the module docstring, as a dict."""
    link = DeckLink(model="telemetry")
    dt = 1.0 / link.rate_hz
    delay = int(round(link.delay / dt))
    noise = math.radians(link.noise_deg)
    params = seas(n_seas, level, seed, spectrum, natural_period, damping)
    n = params.shape[0]
    steps = int(duration / dt)
    state = np.zeros((steps, n, 3))
    for k in range(steps):
        deck_state(params, k * dt, state[k])
    truth = state[:, :, :2]
    rng = np.random.default_rng(seed)
    meas = truth + noise * rng.standard_normal(truth.shape)
    arrived = rng.random((steps, n)) >= link.dropout
    heave = state[:, :, 2] + link.heave_noise_m * rng.standard_normal((steps, n))
    bank = DeckAttitudeBank(n, dt, noise, predictor=predictor, heave=with_heave)
    on = np.ones(n, dtype=bool)
    err = {lead: [] for lead in leads}
    pers = {lead: [] for lead in leads}
    z2 = {lead: [] for lead in leads}  # the forecast's squared error over its variance
    nis = np.full((steps, n, 2), np.nan)
    nees = np.full((steps, n, 2), np.nan)
    every = int(round(1.0 / dt))
    horizon = int(round(max(leads) / dt))
    for k in range(delay, steps):
        taken = k - delay  # the packet measured then arrives now
        bank.frame(on, arrived[taken], meas[taken], taken, heave[taken] if with_heave else None)
        ready = np.flatnonzero(bank.ready & arrived[taken])
        for j, ax in enumerate(bank.axes):
            nis[k, ready, j] = ax.nu[ready] ** 2 / ax.s[ready]
            for v in ready:
                mean, std = ax.estimate(int(v))
                nees[k, v, j] = (mean[0] - truth[taken, v, j]) ** 2 / std[0] ** 2
        if k % every or k + horizon >= steps or k * dt < start:
            continue
        for v in np.flatnonzero(bank.ready):
            age = k - int(bank.taken[v])
            mean, std = bank.forecast(int(v), age + horizon)
            for lead in leads:
                h = int(round(lead / dt))
                e = mean[age + h - 1] - truth[k + h, v]
                err[lead].extend(e)
                z2[lead].extend((e / std[age + h - 1]) ** 2)
                pers[lead].extend(bank.last[v] - truth[k + h, v])
    out = {"seas": n, "tilt_rms_deg": math.degrees(float(np.sqrt(np.mean(
        truth[int(60 / dt):] ** 2)))), "leads": {}, "consistency": {}}  # fmt: skip
    for lead in leads:
        e = math.degrees(float(np.sqrt(np.mean(np.square(err[lead])))))
        p = math.degrees(float(np.sqrt(np.mean(np.square(pers[lead])))))
        out["leads"][lead] = {"filter_deg": e, "persistence_deg": p, "ratio": e / p,
                              "forecasts": len(err[lead]),
                              "normalised_error": float(np.mean(z2[lead]))}  # fmt: skip
    for name, vals in (("NIS", nis), ("NEES", nees)):
        # Bar-Shalom's test over the Monte-Carlo runs: at each packet, the mean over the seas
        # (M of them, each axis 1 dof) against chi2(M) / M; the share of packets inside
        flat = vals.reshape(steps, -1)
        m = np.sum(np.isfinite(flat), axis=1)
        use = m >= 0.9 * flat.shape[1]
        mean_t = np.nanmean(flat[use], axis=1)
        lo, hi = chi2.ppf(0.025, m[use]) / m[use], chi2.ppf(0.975, m[use]) / m[use]
        out["consistency"][name] = {
            "mean": float(np.mean(mean_t)), "bounds": (float(np.mean(lo)), float(np.mean(hi))),
            "inside": float(np.mean((mean_t >= lo) & (mean_t <= hi))),
            "packets": int(use.sum()),
        }  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seas", type=int, default=200)
    ap.add_argument("--sea-state", type=int, default=4)
    ap.add_argument("--spectrum", default="jonswap", choices=("jonswap", "pm"))
    ap.add_argument("--natural-period", type=float, default=1.5)
    ap.add_argument("--damping", type=float, default=0.15)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=150.0)
    ap.add_argument("--leads", type=float, nargs="+", default=[1.0, 2.0])
    ap.add_argument("--predictor", default="direct", choices=TILT_PREDICTORS)
    ap.add_argument("--start", type=float, default=60.0)
    ap.add_argument("--no-heave", action="store_true",
                    help="packets without the buoy's heave (the angles alone)")
    a = ap.parse_args()
    t0, c0 = time.perf_counter(), time.process_time()
    r = evaluate(a.seas, a.sea_state, a.seed, a.spectrum, a.natural_period, a.damping,
                 a.duration, tuple(a.leads), a.predictor, a.start,
                 not a.no_heave)  # fmt: skip
    print(f"{r['seas']} seas, Beaufort {a.sea_state}, {a.spectrum}, buoy {a.natural_period:g} s "
          f"/ damping {a.damping:g}; deck tilt angle RMS {r['tilt_rms_deg']:.2f} deg per axis")
    for lead, v in r["leads"].items():
        print(f"  {lead:g} s ahead: filter RMS {v['filter_deg']:.3f} deg, persistence "
              f"{v['persistence_deg']:.3f} deg, ratio {v['ratio']:.3f} ({v['forecasts']} "
              f"forecasts); squared error over the forecast's variance {v['normalised_error']:.2f}")
    for name, v in r["consistency"].items():
        print(f"  {name}: mean over the seas at each packet {v['mean']:.3f} (its 95 % bounds "
              f"{v['bounds'][0]:.3f}..{v['bounds'][1]:.3f}), inside them at "
              f"{100 * v['inside']:.1f} % of {v['packets']} packets; 1 dof per axis")
    print(f"  {time.perf_counter() - t0:.1f} s wall, {time.process_time() - c0:.1f} s CPU")


if __name__ == "__main__":
    main()
