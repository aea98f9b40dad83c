"""Consistency of the filters in the loop (issue 15): NEES and NIS over many missions.

Flies ``--samples`` missions (Section 8-1's start and seas, or a JONSWAP sea with
``--jonswap``) with the estimators in the loop and records, every control step, the
navigation EKF's a-priori error against the truth normalised by its covariance (NEES of
position and body velocity, 6 degrees of freedom) and its innovations (NIS of camera x, y and
barometer); and every camera frame, the heave filters' NEES of deck height and rate (2 degrees
of freedom) and their NIS: the thesis's Section 6-2 filter and the component Kalman filter of
``mission.deck_strategy = "components"``.

For ``N`` runs the mean of ``N`` draws of a chi-square of ``d`` degrees of freedom lies within
``[chi2(0.025, N d), chi2(0.975, N d)] / N`` 95 % of the time (Bar-Shalom's test): the script
prints each statistic's mean over the runs and instants of a phase, the bounds, and the
fraction of instants whose mean over the runs falls inside them. The test assumes each run's
initial error is a draw from the filter's initial covariance: ``estimation.initial_error =
"drawn"`` (as ``docs/configs/consistent-ekf.toml`` sets it) makes it so; with the default the
filters start at the truth, and the script says so.

    python benchmarks/consistency.py --samples 200 [--jonswap HS,TP] [--config FILE]
        [--deck-strategy thesis] [--deck-measurement arrival|validity] [--seed 1000]
        [--initial-error none|drawn]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from scipy.stats import chi2

from buoyland.config import load_config
from buoyland.config.io import with_overrides
from buoyland.estimation import navigation as nav
from buoyland.estimation import registry
from buoyland.mission import autoland as msn
from buoyland.mission import conditions
from buoyland.plant.environment import platform_height, platform_rate
from buoyland.plant.layout import P_PLAT_H
from buoyland.sim import api, assembly


class Recorder:
    """What one campaign leaves: per step the EKF's NEES and NIS, per frame the heave's."""

    def __init__(self) -> None:
        self.nav: list[tuple] = []
        self.heave: list[tuple] = []
        self.params: np.ndarray | None = None
        self.mission: msn.Mission | None = None


REC = Recorder()
BARO_BIAS = [0.0]


def _quad(e: np.ndarray, p: np.ndarray) -> np.ndarray:
    return np.einsum("ni,ni->n", e, np.linalg.solve(p, e[..., None])[..., 0])


class RecordingNavigator(nav.Navigator):
    """The EKF, its a-priori NEES recorded before each step: the state held is the
    prediction for the delayed horizon (this step less the vehicle's camera delay), compared
    with the truth of that step, kept in a ring of the last steps."""

    def estimate(self, t, truth, u_m, params, work, active=None):  # type: ignore[no-untyped-def]
        k = self.step_index
        lag = self.horizon_lag()
        depth = self.history.shape[1]
        if not hasattr(self, "_truth"):
            self._truth = np.zeros((depth, truth.shape[0], 6))
        self._truth[k % depth] = truth[:, 0:6]
        j = k - lag
        rows = np.arange(truth.shape[0])
        x = self.horizon_state()[:, :6]
        p = self.covariance()[:, :6, :6]
        e = np.where((j >= 0)[:, None], x - self._truth[np.maximum(j, 0) % depth, rows], np.nan)
        nees = (_quad(e, p), _quad(e[:, :3], p[:, :3, :3]), _quad(e[:, 3:], p[:, 3:, 3:]))
        out = super().estimate(t, truth, u_m, params, work, active)
        row = self.log_row()  # the horizon's innovations (NaN where no fix)
        nis_cam = row[:, 0] ** 2 / row[:, 3] + row[:, 1] ** 2 / row[:, 4]
        nis_baro = row[:, 2] ** 2 / row[:, 5]
        if t > 0 and REC.mission is not None:
            REC.nav.append((t, REC.mission.mode.copy(), *nees, nis_cam, nis_baro))
        return out


_references = msn.Mission.references


def _recording_references(self, t, xh, out):  # type: ignore[no-untyped-def]
    REC.mission = self
    r = _references(self, t, xh, out)
    sen = self.estimator.sensors
    if sen.camera_valid_step < 0 or REC.params is None:
        return r
    n = self.n
    par = REC.params
    tv = sen.camera_valid_steps * self.dt  # the image's time: the deck the frame measured
    idx = np.arange(n)
    zt = platform_height(tv, par)[idx, idx] - par[:, P_PLAT_H]
    vt = platform_rate(tv, par)[idx, idx]
    hb = self.heave
    run = hb.active & hb.started
    z_osc = hb.x[:, 0] + hb.x[:, 3] + hb.offset  # the filter's height, its offset included
    e = np.stack([z_osc - (zt + par[:, P_PLAT_H]) - BARO_BIAS[0], hb.x[:, 1] - vt], axis=1)
    # the height's variance is that of the oscillation and the offset together
    hz = np.array([1.0, 0.0, 0.0, 1.0])
    p = np.empty((n, 2, 2))
    p[:, 0, 0] = np.einsum("i,nij,j->n", hz, hb.p, hz)
    p[:, 0, 1] = p[:, 1, 0] = hb.p[:, 1, 0] + hb.p[:, 1, 3]
    p[:, 1, 1] = hb.p[:, 1, 1]
    nees_osc = np.where(run, _quad(e, np.where(run[:, None, None], p, np.eye(2))), np.nan)
    nis_osc = hb.nis[idx, (hb.nis_count - 1) % hb.nis.shape[1]]
    kf = self.ar if isinstance(self.ar, msn.SpectralDeckBank) else None
    if kf is not None:  # its estimate is of the next frame (one frame after the image)
        zt1 = platform_height(tv + 0.1, par)[idx, idx]
        vt1 = platform_rate(tv + 0.1, par)[idx, idx]
        # the deck as measured: the barometer reads its bias above the truth (Eq. 3-49)
        ek = np.stack([kf.z - zt1 - BARO_BIAS[0], kf.z_dot - vt1], axis=1)
        pk = np.empty((n, 2, 2))  # the height and rate's covariance one frame on
        pk[:, 0, 0], pk[:, 1, 1] = kf.z_std**2, kf.z_dot_std**2
        pk[:, 0, 1] = pk[:, 1, 0] = kf.z_z_dot_cov
        ok = kf.ready & (pk[:, 0, 0] > 0)
        nees_kf = np.where(ok, _quad(ek, np.where(ok[:, None, None], pk, np.eye(2))), np.nan)
        nis_kf = np.where(kf.ready, kf.nu**2 / kf.s, np.nan)
    else:
        nees_kf = nis_kf = np.full(n, np.nan)
    REC.heave.append((t, nees_osc, np.where(run, nis_osc, np.nan), nees_kf, nis_kf))
    return r


def _bounds(dof: int, runs: int) -> tuple[float, float]:
    return chi2.ppf(0.025, dof * runs) / runs, chi2.ppf(0.975, dof * runs) / runs


def _report(name: str, values: np.ndarray, dof: int) -> None:
    """Mean over runs and instants, and the fraction of instants whose run-mean is inside
    the bounds (instants with at least 10 runs)."""
    counts = np.sum(np.isfinite(values), axis=1)
    use = counts >= 10
    if not use.any():
        print(f"  {name:34s} no data")
        return
    means = np.nanmean(values[use], axis=1)
    runs = int(np.median(counts[use]))
    lo, hi = _bounds(dof, runs)
    inside = np.mean([_bounds(dof, int(c))[0] <= m <= _bounds(dof, int(c))[1]
                      for m, c in zip(means[::10], counts[use][::10], strict=True)])  # fmt: skip
    print(f"  {name:34s} mean {np.nanmean(values[use]):6.3f} (d = {dof}; {runs} runs: "
          f"{lo:.2f}..{hi:.2f}), instants inside {100 * inside:5.1f} %")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--controller", default="ibks")
    ap.add_argument(
        "--jonswap",
        default=None,
        metavar="HS,TP",
        help="a JONSWAP sea of this H_s (m) and T_p (s), 32 components, a new "
        "realisation per mission, instead of Section 8-1's three sinusoids",
    )
    ap.add_argument("--config", default=None)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument(
        "--deck-strategy",
        default="components",
        choices=("components", "thesis"),
        help="thesis: the Section 6-2 filter alone gives the permission, so its "
        "statistics cover the whole observation",
    )
    ap.add_argument(
        "--deck-measurement",
        default=None,
        choices=("arrival", "validity"),
        help="mission.deck_measurement for the run (default: the configuration's own; "
        "docs/results.md's heave figures use validity)",
    )
    ap.add_argument(
        "--initial-error",
        default=None,
        choices=("none", "drawn"),
        help="estimation.initial_error for the run (default: the configuration's own; "
        "drawn: each filter starts at a draw from its initial covariance, as the test "
        "assumes)",
    )
    args = ap.parse_args()
    cfg = load_config(args.config) if args.config else None
    if cfg is None:
        from buoyland.config import Config

        cfg = Config()
    overrides = {"mission.deck_strategy": args.deck_strategy}
    if args.deck_measurement:
        overrides["mission.deck_measurement"] = args.deck_measurement
    if args.initial_error:
        overrides["estimation.initial_error"] = args.initial_error
    cfg = with_overrides(cfg, overrides)
    world = "Section 8-1 seas"
    if args.jonswap:
        hs, tp = (float(v) for v in args.jonswap.split(","))
        world = f"JONSWAP H_s {hs:g} m, T_p {tp:g} s"
    if args.jonswap:  # one silent wave: the mission then draws no sinusoids of its own
        from buoyland.config import Sea, Wave

        plat = dataclasses.replace(cfg.environment.platform, waves=(Wave(amplitude=0.0),))
        env = dataclasses.replace(cfg.environment, platform=plat,
                                  sea=Sea(spectrum="jonswap", significant_height=hs,
                                          peak_period=tp))  # fmt: skip
        cfg = dataclasses.replace(cfg, environment=env)
        drawn = conditions.drawn_conditions

        def own_sea(c, seed):  # type: ignore[no-untyped-def]
            sea = dataclasses.replace(c.environment.sea, seed=seed % 10**9)
            c = dataclasses.replace(c, environment=dataclasses.replace(c.environment, sea=sea))
            return drawn(c, seed)

        api.drawn_conditions = own_sea  # each mission its own realisation
    BARO_BIAS[0] = cfg.sensors.barometer.bias
    registry.Navigator = RecordingNavigator  # type: ignore[misc]
    msn.Mission.references = _recording_references  # type: ignore[method-assign]
    run_batch = assembly.run_batch

    def recording_run_batch(params, *a, **k):  # type: ignore[no-untyped-def]
        REC.params = params
        return run_batch(params, *a, **k)

    assembly.run_batch = recording_run_batch  # type: ignore[assignment]
    wall, cpu = time.perf_counter(), time.process_time()
    seeds = list(range(args.seed, args.seed + args.samples))
    res = api.simulate_batch("mission", controller=args.controller, seeds=seeds,
                             estimator="ekf", config=cfg)  # fmt: skip
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    ended = np.array([r.summary["event_time_s"] or np.inf for r in res])
    print(f"{args.samples} missions ({args.controller}, {world}, EKF, heave model "
          f"{args.deck_strategy}) in {wall:.1f} s wall, {cpu:.1f} s CPU")  # fmt: skip
    names = ("t", "mode", "nees6", "nees_pos", "nees_vel", "nis_cam", "nis_baro")
    cols = {k: np.array([r[i] for r in REC.nav]) for i, k in enumerate(names)}
    alive = cols["t"][:, None] < ended[None, :]
    mode = cols["mode"]
    phases = (
        ("tracking", mode == msn.TRACKING),
        ("observation", mode == msn.OBSERVATION),
        ("landing", mode >= msn.LAND_INERTIAL),
        ("search (GPS)", mode == msn.SEARCH),
    )
    if cfg.estimation.initial_error == "none":
        print("note: the filters start at the truth (estimation.initial_error = 'none'), not at "
              "a draw from their initial covariance: the NEES of the first seconds reads low "
              "by construction (docs/design.md, 'The error-state navigation filter')")  # fmt: skip
    print("navigation EKF (a priori, per control step):")
    for phase, sel in phases:
        m = sel & alive
        print(f" {phase}")
        _report("NEES position+velocity", np.where(m, cols["nees6"], np.nan), 6)
        _report("NEES position", np.where(m, cols["nees_pos"], np.nan), 3)
        _report("NEES velocity", np.where(m, cols["nees_vel"], np.nan), 3)
        _report("NIS camera x-y", np.where(m, cols["nis_cam"], np.nan), 2)
        _report("NIS barometer", np.where(m, cols["nis_baro"], np.nan), 1)
    th = np.array([r[0] for r in REC.heave])
    alive_h = th[:, None] < ended[None, :]
    names = ("nees_osc", "nis_osc", "nees_kf", "nis_kf")
    h = {k: np.where(alive_h, np.array([r[i + 1] for r in REC.heave]), np.nan)
         for i, k in enumerate(names)}  # fmt: skip
    print("heave filters (per camera frame, once running):")
    _report("Section 6-2 filter NEES z, z_dot", h["nees_osc"], 2)
    _report("Section 6-2 filter NIS", h["nis_osc"], 1)
    _report("component filter NEES z, z_dot", h["nees_kf"], 2)
    _report("component filter NIS", h["nis_kf"], 1)


if __name__ == "__main__":
    main()
