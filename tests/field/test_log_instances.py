"""Real logs hold several of a thing: two barometers, two EKF cores, two systems on one link;
and a telemetry log's receive times come in bursts. Logs written by independent writers
(hand-packed DataFlash, pymavlink's own encoder): each instance read by name, mixing refused
with a message that names the choices, the vehicle's clock preferred, pressures made heights."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from buoyland.cli import main
from buoyland.field.heave_records import pressure_height, read_heave_record
from buoyland.io import LogInputError, read_series, read_trajectory
from helpers import write_dataflash_messages, write_tlog_messages

pytest.importorskip("pymavlink")


def _heave(t: np.ndarray, phase: float) -> np.ndarray:
    return 0.5 * np.sin(2 * np.pi * t / 8.0 + phase) + 0.2 * np.sin(2 * np.pi * t / 5.0)


@pytest.fixture
def two_baros_two_cores(tmp_path):
    """A DataFlash log as ArduPilot writes one with two barometers and two EKF3 cores: BARO
    rows of instance 0 and 1 at the same TimeUS (I = 0, 1), XKF1 rows of core 0 and 1 (C),
    an ATT at the primary's attitude; 120 s at 10 Hz. Instance 1's barometer reads 0.3 m
    above instance 0 and the cores' north positions differ by 0.15 m."""
    t = np.arange(0.0, 120.0, 0.1)
    tt = np.repeat(t, 2)
    inst = np.tile([0, 1], t.size)
    z = _heave(tt, 0.0) + 0.3 * inst
    press = 101325.0 * (1 - 2.25577e-5 * z) ** 5.25588  # the ISA at those heights
    baro = np.column_stack([inst, z, press])
    core = np.column_stack([inst, 1.0 + 0.15 * inst, np.full(tt.size, -2.0),
                            np.full(tt.size, -3.0)])  # fmt: skip
    att = np.column_stack([2.0 * np.sin(0.2 * t), np.zeros(t.size), np.full(t.size, 90.0)])
    path = tmp_path / "two.bin"
    write_dataflash_messages(path, {
        "BARO": (["I", "Alt", "Press"], tt, baro, "Bff"),
        "XKF1": (["C", "PN", "PE", "PD"], tt, core, "Bfff"),
        "ATT": (["Roll", "Pitch", "Yaw"], t, att),
    })  # fmt: skip
    return path, t, z.reshape(-1, 2)


def test_dataflash_instances_are_read_by_name_and_never_mixed(two_baros_two_cores) -> None:
    path, t, z = two_baros_two_cores
    with pytest.raises(LogInputError, match=r"BARO holds 2 instances \(I = 0, 1\): name one, "
                                            r"e.g. BARO\[0\].Alt"):  # fmt: skip
        read_series(path, "BARO.Alt")
    for i in (0, 1):
        s = read_series(path, f"BARO[{i}].Alt")
        np.testing.assert_allclose(s.t, t, atol=1e-9)
        np.testing.assert_array_equal(s.values, z[:, i].astype(np.float32))
        assert s.clock == "TimeUS"
    with pytest.raises(LogInputError, match=r"no BARO instance 2 \(I = 0, 1 in the log\)"):
        read_series(path, "BARO[2].Alt")
    with pytest.raises(LogInputError, match=r"ATT has one instance"):
        read_series(path, "ATT[1].Roll")
    with pytest.raises(LogInputError, match=r"XKF1 holds 2 instances \(C = 0, 1\)"):
        read_trajectory(path, position=True)
    traj = read_trajectory(path, position=True, instance="1")
    np.testing.assert_allclose(traj.position[:, 0], 1.15, atol=1e-6)  # core 1 only, no jump
    assert np.all(np.diff(traj.pos_t) > 0)


def test_heave_commands_take_an_instance_and_refuse_without_one(two_baros_two_cores,
                                                                tmp_path) -> None:  # fmt: skip
    path, t, z = two_baros_two_cores
    r = CliRunner().invoke(main, ["heave", "estimate", str(path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "BARO holds 2 instances" in r.output, r.output
    assert not (tmp_path / "o").exists()
    rec = read_heave_record(path, "BARO[1].Alt")
    np.testing.assert_allclose(rec.z, z[:, 1].astype(np.float32), atol=1e-6)
    # the same barometer's pressures, made heights by the ISA: 0.3 m above instance 0's,
    # within 2 mm (float32 pressures hold 0.8 mm of height at 101 kPa)
    rec0 = read_heave_record(path, "BARO[0].Press")
    rec1 = read_heave_record(path, "BARO[1].Press")
    assert rec1.heights_from == ("heights from BARO[1].Press (Pa) by the ISA troposphere, zero "
                                 "at 1013.25 hPa")  # fmt: skip
    np.testing.assert_allclose(rec1.z, z[:, 1], atol=2e-3)
    np.testing.assert_allclose(rec1.z - rec0.z, 0.3, atol=2e-3)


def test_the_isa_pressure_height_is_the_standard_atmospheres() -> None:
    """ICAO standard atmosphere: 1001.29 hPa at 100 m, 898.75 hPa at 1000 m, 1013.25 at 0
    (within 0.1 m: the table's pressures are rounded to 0.01 hPa, 0.08 m)."""
    p = np.array([101325.0, 100129.0, 89875.0])
    np.testing.assert_allclose(pressure_height(p, 101325.0), [0.0, 100.0, 1000.0], atol=0.1)


@pytest.fixture
def two_systems(tmp_path):
    """A telemetry log as a ground station records two vehicles on one link, written by
    pymavlink's encoder: VFR_HUD from system 1 (alt 10 m + heave) and system 2 (alt 50 m),
    interleaved at 10 Hz each; SCALED_PRESSURE from system 1 whose time_boot_ms steps a
    steady 0.1 s while the receive times come in bursts, ten messages 1 ms apart once a
    second (what a radio modem's buffering does)."""
    import os

    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import common as mav

    t = np.arange(0.0, 120.0, 0.1)
    z = _heave(t, 0.4)
    epoch = 1.7e9
    rows = []
    for k, tk in enumerate(t):
        burst = epoch + np.floor(tk) + 1.0 + 0.001 * (k % 10)  # received at the next second
        rows.append((epoch + tk, 1, 1, mav.MAVLink_vfr_hud_message(0, 0, 0, 0, 10 + z[k], 0)))
        rows.append((epoch + tk + 0.01, 2, 1, mav.MAVLink_vfr_hud_message(0, 0, 0, 0, 50.0, 0)))
        hpa = 1013.25 * (1 - 2.25577e-5 * z[k]) ** 5.25588
        rows.append((burst, 1, 1, mav.MAVLink_scaled_pressure_message(
            int(round(1000 * (tk + 100.0))), hpa, 0.0, 2000)))  # fmt: skip
    rows.sort(key=lambda r: r[0])
    path = tmp_path / "two.tlog"
    write_tlog_messages(path, rows)
    return path, t, z


def test_a_tlog_of_two_systems_is_read_by_system(two_systems, tmp_path) -> None:
    path, t, z = two_systems
    with pytest.raises(LogInputError, match=r"VFR_HUD comes from 2 senders \(system,component "
                                            r"1,1, 2,1\): name one"):  # fmt: skip
        read_series(path, "VFR_HUD.alt")
    s2 = read_series(path, "VFR_HUD[2].alt")
    assert s2.clock == "received" and np.all(s2.values == 50.0) and s2.values.size == t.size
    s1 = read_series(path, "VFR_HUD[1,1].alt")
    np.testing.assert_allclose(s1.values, (10 + z).astype(np.float32))
    with pytest.raises(LogInputError, match=r"no VFR_HUD from system,component 3"):
        read_series(path, "VFR_HUD[3].alt")
    r = CliRunner().invoke(main, ["heave", "estimate", str(path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "comes from 2 senders" in r.output
    r = CliRunner().invoke(main, ["heave", "estimate", str(path), "--field", "VFR_HUD[1].alt",
                                  "--out", str(tmp_path / "o")])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "times: received" in r.output


def test_the_vehicles_clock_is_used_and_bursts_are_refused(two_systems, tmp_path) -> None:
    """SCALED_PRESSURE carries time_boot_ms: its times are the vehicle's steady 0.1 s steps
    (used as logged, nothing filled), not the bursts; its press_abs (hPa) becomes the heights
    within 1 cm (press_abs is a float32 in hPa: 0.8 mm). The same bursts on a message without
    a clock of its own are refused, also with --max-gap 5 (it filled 4917 % before)."""
    path, t, z = two_systems
    rec = read_heave_record(path, "SCALED_PRESSURE.press_abs")
    assert rec.clock == "time_boot_ms" and not rec.report.resampled
    np.testing.assert_allclose(rec.t, t + 100.0, atol=1e-9)
    np.testing.assert_allclose(rec.z, z, atol=0.01)
    assert "zero at 1013.25 hPa" in rec.heights_from
    from buoyland.io import resample_uniform

    burst_t = 1.7e9 + np.floor(t) + 1.0 + 0.001 * (np.arange(t.size) % 10)
    with pytest.raises(LogInputError, match=r"the times come in bursts .* receive times, not "
                                            r"sample times"):  # fmt: skip
        resample_uniform(burst_t, z, max_gap=5.0)


SAMPLE_ULOG = Path(__file__).parent.parent / "data" / "px4" / "sample_log_small.ulg"


def test_a_public_px4_log() -> None:
    """pyulog's own sample (6.5 s of a PX4 flight, two barometers, NOTICE.md): sensor_baro
    is refused without an instance and read with one (6 samples, in mbar as older PX4
    releases logged it); the heights this project makes from vehicle_air_data.baro_pressure_pa
    with the ISA are PX4's own baro_alt_meter within 2 cm (0.02 % at 86 m: PX4 computes in
    float32); the attitude and local position read as a trajectory."""
    pytest.importorskip("pyulog")
    with pytest.raises(LogInputError, match=r"sensor_baro has 2 instances \(0, 1\)"):
        read_series(SAMPLE_ULOG, "sensor_baro.pressure")
    baro = read_series(SAMPLE_ULOG, "sensor_baro[1].pressure")
    assert baro.values.size == 6 and 990 < baro.values.mean() < 1010
    alt = read_series(SAMPLE_ULOG, "vehicle_air_data.baro_alt_meter")
    pa = read_series(SAMPLE_ULOG, "vehicle_air_data.baro_pressure_pa")
    np.testing.assert_allclose(pressure_height(pa.values, 101325.0), alt.values, atol=0.02)
    traj = read_trajectory(SAMPLE_ULOG, position=True)
    assert traj.t.size > 1000 and np.all(np.isfinite(traj.attitude))
    assert traj.position is not None and traj.position.shape[1] == 3
