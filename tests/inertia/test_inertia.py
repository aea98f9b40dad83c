"""Inertia determination, chapter 4: analytic methods, experiment processing, test signals."""

import dataclasses
import math
import re
import shutil

import numpy as np
import pytest
from click.testing import CliRunner
from numpy.testing import assert_allclose

from buoyland.cli import main
from buoyland.inertia import (
    Component,
    InertiaInputError,
    TurntableSetup,
    appendix_a2,
    component_inertia,
    fit_sine,
    mass_properties,
    point_masses,
    process_experiment,
    read_log,
    simulate_experiment,
)
from buoyland.inertia.analytic import components_from_dict
from buoyland.inertia.design import max_frequency, torque_ratio

# --- analytic -------------------------------------------------------------------------------


def test_point_masses_eq_4_11():
    """Eq. 4-11 with Appendix A-2 (0.061 kg at 0.171 m): 0.0036, 0.0036, 0.0071 kg m^2 (Table 4-3,
    four printed digits)."""
    i = point_masses(0.061, 0.171)
    assert_allclose(i, [0.0036, 0.0036, 0.0071], atol=5e-5)
    assert i[0] == pytest.approx(2 * 0.061 * 0.171**2, rel=1e-15)


def test_centre_of_mass_eq_4_15():
    """Eq. 4-15 with Appendix A-2: z_CM = (4 * 0.0275 * 0.061 + 2 * 0.005 * 0.0935 + 0.03 * 0.158)
    / 0.589 = 0.02103 m (thesis: 0.021 m)."""
    mp = mass_properties(appendix_a2())
    expected = (4 * 0.0275 * 0.061 + 2 * 0.005 * 0.0935 + 0.03 * 0.158) / (
        4 * 0.061 + 2 * 0.0935 + 0.158
    )
    assert mp.center_of_mass[2] == pytest.approx(expected, rel=1e-12)
    assert mp.center_of_mass[2] == pytest.approx(0.021, abs=5e-4)
    assert mp.mass == pytest.approx(0.589)
    assert_allclose(mp.center_of_mass[:2], 0.0, atol=1e-15)


def test_shape_inertias_by_hand():
    """Eq. 4-12 (corrected: M r^2/2 about the axis), 4-13, 4-14 on hand-computed values."""
    cyl = Component("c", "cylinder", 2.0, (0, 0, 0), radius=0.1, length=0.4, axis="z")
    assert_allclose(
        component_inertia(cyl), [0.25 * 2 * 0.01 + 2 * 0.16 / 12] * 2 + [0.5 * 2 * 0.01]
    )
    rod = Component("r", "rod", 3.0, (0, 0, 0), length=2.0, axis="x")
    assert_allclose(component_inertia(rod), [0.0, 1.0, 1.0])
    box = Component("b", "box", 12.0, (0, 0, 0), size=(1.0, 2.0, 3.0))
    assert_allclose(component_inertia(box), [4 + 9, 1 + 9, 1 + 4])
    assert_allclose(component_inertia(Component("p", "point", 1.0, (1, 2, 3))), 0.0)


def test_parallel_axis_theorem():
    """Eq. 4-9: two 1 kg points at +-1 m on x: I_yy = I_zz = 2, I_xx = 0; a box moved off the
    centre adds M d^2."""
    mp = mass_properties(
        [Component("a", "point", 1.0, (1, 0, 0)), Component("b", "point", 1.0, (-1, 0, 0))]
    )
    assert_allclose(mp.principal, [0.0, 2.0, 2.0])
    box = Component("b", "box", 6.0, (0, 0, 0), size=(1.0, 1.0, 1.0))
    far = Component("f", "point", 1e-12, (0, 0, 0))
    moved = dataclasses.replace(box, position=(0.0, 0.0, 0.5))
    i0 = mass_properties([box]).principal
    i1 = mass_properties(
        [moved, dataclasses.replace(far, position=(0, 0, -1e9))]
    )  # CM barely moves
    assert i1.principal[2] == pytest.approx(i0[2], rel=1e-9)


def test_geometric_shapes_next_to_table_4_3():
    """The Appendix A-2 shapes give I_xx 0.004641, I_yy 0.004714, I_zz 0.009121 kg m^2 (hand
    sum of the parts below), 7.2 %, 5.7 % and 4.0 % under Table 4-3's 0.0050, 0.0050, 0.0095
    (see docs/results.md for why)."""
    cm_z = 0.0210272
    motors_zz = 4 * (0.5 * 0.061 * 0.014**2 + 0.061 * 0.171**2)
    motor_diam = 0.25 * 0.061 * 0.014**2 + 0.061 * 0.035**2 / 12
    dz_m = 0.0275 - cm_z
    motors_xx = 2 * (motor_diam + 0.061 * dz_m**2) + 2 * (motor_diam + 0.061 * (0.171**2 + dz_m**2))
    rod = 0.0935 * 0.342**2 / 12
    dz_r = 0.005 - cm_z
    rods_xx = rod + 2 * 0.0935 * dz_r**2
    dz_c = 0.03 - cm_z
    core_xx = 0.158 * (0.05**2 + 0.04**2) / 12 + 0.158 * dz_c**2
    core_yy = 0.158 * (0.09**2 + 0.04**2) / 12 + 0.158 * dz_c**2
    core_zz = 0.158 * (0.09**2 + 0.05**2) / 12
    hand = np.array(
        [
            motors_xx + rods_xx + core_xx,
            motors_xx + rods_xx + core_yy,
            motors_zz + 2 * rod + core_zz,
        ]
    )
    got = mass_properties(appendix_a2()).principal
    assert_allclose(got, hand, rtol=1e-5)
    assert_allclose(got, [0.004641, 0.004714, 0.009121], atol=1e-6)
    rel = (got - np.array([0.0050, 0.0050, 0.0095])) / np.array([0.0050, 0.0050, 0.0095])
    assert_allclose(rel, [-0.072, -0.057, -0.040], atol=0.002)


@pytest.mark.parametrize(
    "data, message",
    [
        ({}, "no [[component]]"),
        (
            {"component": [{"kind": "sphere", "mass": 1, "position": [0, 0, 0]}]},
            "kind: must be one of",
        ),
        (
            {"component": [{"kind": "point", "mass": -1, "position": [0, 0, 0]}]},
            "mass: must be > 0",
        ),
        (
            {"component": [{"kind": "point", "mass": 1, "position": [0, 0]}]},
            "position: must be an array of 3",
        ),
        (
            {"component": [{"kind": "rod", "mass": 1, "position": [0, 0, 0], "length": 1}]},
            "axis: missing",
        ),
        (
            {
                "component": [
                    {"kind": "rod", "mass": 1, "position": [0, 0, 0], "length": 1, "axis": "w"}
                ]
            },
            "axis",
        ),
        (
            {"component": [{"kind": "point", "mass": 1, "position": [0, 0, 0], "radius": 1}]},
            "not a field",
        ),
    ],
)
def test_component_errors_name_the_field(data, message):
    with pytest.raises(InertiaInputError, match=re.escape(message)):
        components_from_dict(data, "air.toml")


# --- fitting and experiment processing -------------------------------------------------------


def test_fit_sine_recovers_parameters_and_honours_constraints():
    """Eq. 4-22..4-24: the fit recovers A, beta and mu from noisy data with a harmonic added;
    a negative-amplitude start is mapped to A > 0 with -pi <= beta <= pi."""
    rng = np.random.default_rng(3)
    t = np.arange(0, 10, 0.001)
    y = -2.0 * np.sin(2 * np.pi * 0.6 * t + 0.4) + 0.3 + 0.05 * np.sin(2 * np.pi * 23 * t)
    y += rng.normal(0, 0.01, t.size)
    fit = fit_sine(t, y, 0.6)
    assert fit.amplitude == pytest.approx(2.0, rel=1e-3)
    assert -math.pi <= fit.phase <= math.pi
    assert math.cos(fit.phase - (0.4 + math.pi)) == pytest.approx(1.0, abs=1e-5)
    assert fit.bias == pytest.approx(0.3, abs=1e-3)
    assert fit.rms_residual == pytest.approx(math.hypot(0.05 / math.sqrt(2), 0.01), rel=0.05)


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exp")
    simulate_experiment(folder, TurntableSetup(), seed=11)
    return folder, process_experiment(folder)


@pytest.mark.slow
def test_virtual_experiment_recovers_inertia_and_d(experiment):
    """End to end at the Table 4-1 noise with vibration, drift and misalignment: inertia within
    2 % and d within 1 mm (the issue's requirement); z_CM = d - h_plate = 0.021 m."""
    _, res = experiment
    truth = TurntableSetup()
    for k, axis in enumerate("xyz"):
        assert res.inertia[axis] == pytest.approx(truth.inertia[k], rel=0.02)
    for axis in "xy":
        assert abs(res.d_estimate[axis] - truth.d) < 1e-3
    assert res.z_cm == pytest.approx(0.021, abs=1e-3)
    assert res.plate_inertia["z"] == pytest.approx(truth.plate_inertia[2], rel=0.2)


@pytest.mark.slow
def test_table_4_2_behaviour(experiment):
    """Table 4-2: the estimates move with d (Eq. 4-26: by W_T sin(theta) / theta_ddot per metre,
    more for run 1 than run 2), and the runs agree best at the right d, 0.023 m."""
    _, res = experiment
    for axis in "xy":
        rows = res.table_4_2[axis]
        d = np.array([float(k) for k in rows])
        vals = np.array(list(rows.values()))
        assert np.all(np.diff(vals, axis=0) > 0)  # increases with d
        slope = np.diff(vals, axis=0).mean(axis=0) / 0.001
        assert slope[0] > slope[1] > 0  # run 1 (30 deg, 0.6 Hz) is more sensitive
        spread = np.abs(vals[:, 0] - vals[:, 1])
        assert d[np.argmin(spread)] == pytest.approx(0.023)


def test_sensor_statistics_match_table_4_1(experiment):
    """The static runs give the Table 4-1 biases (to the drift over the experiment) and a torque
    noise at the sensor resolution (1/32 N mm quantisation dominates the 0.003 N mm noise)."""
    _, res = experiment
    assert res.statistics["Tx_Nmm"]["mean"] == pytest.approx(-17.9243, abs=0.2)
    assert res.statistics["Fz_N"]["mean"] == pytest.approx(-5.3857 - 0.634 * 9.80665, abs=0.01)
    assert res.statistics["Tx_Nmm"]["std"] < 0.1


def _copy(folder, tmp_path):
    dest = tmp_path / "exp"
    shutil.copytree(folder, dest, ignore=shutil.ignore_patterns("results"))
    return dest


@pytest.mark.parametrize(
    "mangle, message",
    [
        (lambda text: text.replace("Tx_Nmm", "Tx_Nm", 1), "wrong unit"),
        (lambda text: text.replace(",Tz_Nmm", "", 1), "missing column 'Tz_Nmm'"),
        (lambda text: "\n".join(text.splitlines()[:50]), "at least 200"),
        (
            lambda text: text.replace("\n", "\nnan,0,0,0,0,0,0\n", 1).replace("t_s,", "t_s,", 1),
            "NaN",
        ),
    ],
)
def test_malformed_log_names_file_and_problem(experiment, tmp_path, mangle, message):
    folder = _copy(experiment[0], tmp_path)
    log = folder / "vehicle_z_run1.csv"
    log.write_text(mangle(log.read_text()))
    with pytest.raises(InertiaInputError, match=message) as err:
        process_experiment(folder)
    assert "vehicle_z_run1.csv" in str(err.value)


def test_non_increasing_time_and_no_static_run(experiment, tmp_path):
    folder = _copy(experiment[0], tmp_path)
    log = folder / "vehicle_z_run1.csv"
    lines = log.read_text().splitlines()
    lines[10], lines[11] = lines[11], lines[10]
    log.write_text("\n".join(lines))
    with pytest.raises(InertiaInputError, match="row 12: time does not increase"):
        read_log(log)
    runs = folder / "runs.toml"
    blocks = runs.read_text().split("[[run]]")
    runs.write_text("[[run]]".join(b for b in blocks if 'motion = "static"' not in b))
    with pytest.raises(InertiaInputError, match="no static run"):
        process_experiment(folder)


@pytest.mark.slow
def test_cli_inertia_commands(experiment, tmp_path):
    r = CliRunner().invoke(main, ["inertia", "analytic"])
    assert r.exit_code == 0 and "0.004641" in r.output and "0.0210" in r.output
    r = CliRunner().invoke(
        main, ["inertia", "experiment", str(experiment[0]), "--out", str(tmp_path / "res")]
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "res" / "results.json").exists() and (
        tmp_path / "res" / "fit_x.png"
    ).exists()
    bad = tmp_path / "empty"
    bad.mkdir()
    r = CliRunner().invoke(main, ["inertia", "experiment", str(bad)])
    assert r.exit_code == 2 and "runs.toml: missing" in r.output
    r = CliRunner().invoke(main, ["inertia", "analytic", str(tmp_path / "nope.toml")])
    assert r.exit_code == 2 and "nope.toml: no such file" in r.output


# --- test-signal design ---------------------------------------------------------------------


def test_design_eq_4_20_and_4_21():
    """Eq. 4-20/4-21: the torque ratio by hand, and max_frequency is its inverse at f_s."""
    w_t = 6.2
    r = torque_ratio(30.0, 0.6, 0.007, 0.25, 0.03, w_t, "x")
    hand = (math.radians(30) * (2 * math.pi * 0.6) ** 2 * 0.007 + 0.03 * w_t * 0.5) / 0.25
    assert float(r) == pytest.approx(hand, rel=1e-12)
    assert float(torque_ratio(30.0, 0.6, 0.007, 0.25, 0.03, w_t, "z")) < hand  # no weight term
    f = max_frequency(30.0, 0.007, 0.25, 0.8, 0.03, w_t, "x")
    assert float(torque_ratio(30.0, f, 0.007, 0.25, 0.03, w_t, "x")) == pytest.approx(
        0.8, rel=1e-12
    )
    assert max_frequency(60.0, 0.007, 0.05, 0.8, 0.03, w_t, "x") == 0.0  # tilt alone too much
