"""The preliminary scenario (Section 7-6) in closed loop, and the engine's batch contract."""

import dataclasses

import numpy as np
import pytest

import buoyland
from buoyland.config import Config, with_overrides
from buoyland.control.allocation import NonlinearAllocation
from buoyland.control.linear import LinearController
from buoyland.plant.params import pack_plant_params
from buoyland.sim.engine import run_batch
from buoyland.sim.scenarios import Preliminary


@pytest.fixture(scope="module")
def nominal():
    return buoyland.simulate("preliminary", "lin")


def test_preliminary_linear_meets_the_requirements(nominal):
    """Issue requirements: horizontal set-point within 5 cm, reference altitude within 10 cm
    (both over the last 10 s of the hover), descent at the commanded rate within 5 %."""
    f = nominal.summary["figures"]
    assert nominal.summary["outcome"] == "flying"
    assert f["horizontal_error_max_m"] < 0.05
    assert f["altitude_error_max_m"] < 0.10
    assert f["sink_rate_error_rel"] < 0.05
    assert f["final_altitude_m"] == pytest.approx(10.0 - 0.5 * 15.0, abs=0.2)


def test_preliminary_response_is_well_damped(nominal):
    """Section 7-6: 'a small overshoot ... a well-damped response'. With tau_x = 1 s and
    tau_u = 0.5 s the position loop overshoots by a few percent of the 2 m offset."""
    f = nominal.summary["figures"]
    assert 0.0 < f["overshoot_north_m"] < 0.1 * 2.0
    assert 0.0 < f["overshoot_east_m"] < 0.1 * 1.5


def test_halving_the_plant_step_changes_figures_by_under_1_percent():
    """Architecture rule: halving the plant step (the default 10 ms -> 5 ms) changes no
    scenario figure by more than 1 % (figures below 1 mm are compared in absolute terms, to
    1e-5 m)."""
    assert Config().simulation.plant_substeps == 1
    cfg2 = Config()
    cfg4 = with_overrides(Config(), {"simulation.plant_substeps": 2})
    f2 = buoyland.simulate("preliminary", config=cfg2).summary["figures"]
    f4 = buoyland.simulate("preliminary", config=cfg4).summary["figures"]
    for key in f2:
        a, b = f2[key], f4[key]
        if abs(b) < 1e-3:
            assert abs(a - b) < 1e-5, key
        else:
            assert abs(a - b) / abs(b) < 0.01, key


def test_timeseries_columns(nominal):
    ts = nominal.timeseries
    for col in ("t", "x", "y", "z", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r",
                "omega1", "omega4", "x_ref", "z_ref", "vd_ff", "Fz_cmd", "Mx_cmd", "u_m1",
                "F1", "platform_height"):  # fmt: skip
        assert col in ts, col
        assert len(ts[col]) == len(ts["t"])
    assert np.all(np.diff(ts["t"]) > 0)
    # hover thrust: the four rotors carry the weight, W / 4 each
    i = np.searchsorted(ts["t"], 20.0)
    assert sum(ts[f"F{j}"][i] for j in range(1, 5)) == pytest.approx(0.5 * 9.8066, rel=1e-3)


def test_batched_closed_loop_equals_one_at_a_time():
    """RotorPy's rule: a batch of vehicles with different (uncertain) plants flies exactly the
    trajectories each flies alone."""
    scen = dataclasses.replace(Preliminary(), t_end=8.0)
    cfgs = [
        with_overrides(Config(), {"uncertainty.mass": m, "uncertainty.motor_time_constant": t})
        for m, t in ((1.0, 1.0), (1.25, 1.3), (0.8, 0.9))
    ]
    params = np.vstack([pack_plant_params(c) for c in cfgs])
    x0 = scen.initial_states(Config(), 3)
    batch = run_batch(
        params,
        x0,
        LinearController(Config(), 3),
        NonlinearAllocation.from_config(Config(), 3),
        scen,
        0.01,
        2,
    )
    for n, c in enumerate(cfgs):
        alone = run_batch(
            pack_plant_params(c),
            x0[:1],
            LinearController(Config(), 1),
            NonlinearAllocation.from_config(Config(), 1),
            scen,
            0.01,
            2,
        )
        np.testing.assert_array_equal(batch.state[:, n], alone.state[:, 0])
    assert not np.allclose(batch.state[:, 0], batch.state[:, 1])


def test_a_run_holds_blas_to_one_thread_and_gives_its_threads_back():
    """The deck filters' BLAS calls are small, and BLAS's own threads spinning beside
    numba's made a sea-world chunk flown in one process 2.4-2.7x slower: while a run flies,
    every BLAS library the process has loaded runs one thread, and afterwards the count it
    had before is back."""
    from threadpoolctl import threadpool_info, threadpool_limits

    seen: list[list[int]] = []

    class Watching(Preliminary):
        def references(self, t, xh, out):
            if not seen:
                seen.append([i["num_threads"] for i in threadpool_info()
                             if i["user_api"] == "blas"])  # fmt: skip
            return super().references(t, xh, out)

    scen = dataclasses.replace(Watching(), t_end=0.05)
    with threadpool_limits(limits=2, user_api="blas"):
        before = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
        run_batch(pack_plant_params(Config()), scen.initial_states(Config(), 1),
                  LinearController(Config(), 1), NonlinearAllocation.from_config(Config(), 1),
                  scen, 0.01, 1)  # fmt: skip
        after = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    assert before and all(n == 2 for n in before)
    assert seen == [[1] * len(before)]
    assert after == before


def test_mass_uncertainty_gives_steady_sink_rate_error():
    """Section 8-5-1: without integral action a heavier plant (epsilon 1.25) sinks faster than
    commanded, by the thrust deficit over K_w: dw = (m - m0) g / |K_w| = 0.125 * 9.81 / 2.5
    = 0.49 m/s in the linearised loop (here 0.5 -> about 1.0 m/s, the thesis's 1.0 m/s)."""
    r = buoyland.simulate("preliminary", uncertainty={"mass": 1.25})
    sink = r.summary["figures"]["sink_rate_mean_mps"]
    assert sink == pytest.approx(0.5 + 0.125 * 9.80665 / 2.5, rel=0.05)
