"""From simulator to field tool (issue 16): logs in, video in, a robust detector, LANDING_TARGET
out, and the batch API."""

import json
import math
import socket
import threading
import time

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from buoyland.cli import main
from buoyland.estimation.deck.heave import narrow_band_sea
from buoyland.field.heave_records import HeaveInputError, estimate_record, read_heave_record
from buoyland.io import LogInputError, read_series, resample_uniform
from buoyland.vision import Detector, Scene, VisionInputError, render, true_relative_position
from helpers import (
    write_dataflash,
    write_dataflash_messages,
    write_tlog,
    write_ulog,
    write_ulog_topics,
)

PERIOD = 12.0  # s, the spectral peak of the test sea (narrow_band_sea, Eq. 6-52 stretched)


def _sea(duration=240.0, dt=0.1, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    t = 3.0 + np.arange(0.0, duration, dt) + rng.uniform(-jitter, jitter, int(duration / dt))
    return t, narrow_band_sea(PERIOD, t) + rng.normal(0, 0.02, t.size)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["ulog", "dataflash"])
def test_a_logged_heave_reaches_the_estimator(tmp_path, kind):
    """A PX4 ULog (vehicle_air_data.baro_alt_meter, us timestamps) and an ArduPilot DataFlash
    log (BARO.Alt, TimeUS) of a 12 s sea at 10 Hz with 5 ms jitter: read by field, resampled
    with a report, and the spectral peak found within one FFT bin (1/240 s = 4 mHz)."""
    t, z = _sea(jitter=0.005)
    path = tmp_path / ("sea.ulg" if kind == "ulog" else "sea.bin")
    (write_ulog if kind == "ulog" else write_dataflash)(
        path, *(("vehicle_air_data", "baro_alt_meter") if kind == "ulog" else ("BARO", "Alt")),
        t, z,
    )  # fmt: skip
    s = read_series(path)
    assert s.format == kind and len(s.t) == len(t)
    np.testing.assert_allclose(s.t, np.round(t * 1e6) * 1e-6, atol=1e-9)  # us resolution
    np.testing.assert_allclose(s.values, z.astype(np.float32), rtol=0, atol=0)
    rec = read_heave_record(path)
    assert rec.report.resampled and rec.report.gaps == 0 and 0.04 < rec.report.jitter < 0.11
    res = estimate_record(rec.t, rec.z)
    assert res["spectral_peak_hz"] == pytest.approx(1 / PERIOD, abs=1 / 240)
    r = CliRunner().invoke(main, ["heave", "estimate", str(path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    assert "resampled onto a uniform 0.1 s grid" in r.output
    summary = json.loads((tmp_path / "o" / "heave.json").read_text())
    assert summary["source"]["format"] == kind and summary["source"]["resampling"]["resampled"]


def test_a_telemetry_log_with_epoch_times(tmp_path):
    """A MAVLink .tlog (VFR_HUD.alt, epoch-microsecond stamps as QGroundControl records):
    read by its suffix, times in epoch seconds, steps kept to the microsecond."""
    t, z = _sea(duration=80.0)
    write_tlog(tmp_path / "f.tlog", 1.7e9 + t, z)
    s = read_series(tmp_path / "f.tlog")
    assert s.format == "tlog" and s.field == "VFR_HUD.alt" and len(s.t) == len(t)
    np.testing.assert_allclose(s.t - 1.7e9, t, atol=1e-6)
    np.testing.assert_allclose(s.values, z.astype(np.float32), atol=0)


def test_pyulog_writes_what_the_reader_reads(tmp_path):
    """A ULog parsed and written again by pyulog's own writer reads the same."""
    from pyulog import ULog

    t, z = _sea(duration=60.0)
    write_ulog(tmp_path / "a.ulg", "vehicle_air_data", "baro_alt_meter", t, z)
    ULog(str(tmp_path / "a.ulg")).write_ulog(str(tmp_path / "b.ulg"))
    a, b = read_series(tmp_path / "a.ulg"), read_series(tmp_path / "b.ulg")
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.t, b.t)


def test_log_fields_and_topics_are_named_when_missing(tmp_path):
    t, z = _sea(duration=30.0)
    write_ulog(tmp_path / "a.ulg", "vehicle_air_data", "baro_alt_meter", t, z)
    write_dataflash(tmp_path / "a.bin", "BARO", "Alt", t, z)
    for path, field, message in (
        ("a.ulg", "vehicle_gps_position.alt", "no topic 'vehicle_gps_position'"),
        ("a.ulg", "vehicle_air_data.rho", "has no field 'rho' (baro_alt_meter)"),
        ("a.bin", "GPS.Alt", "no GPS message in the log; it has: BARO"),
        ("a.bin", "BARO.Press", "BARO has no field 'Press' (TimeUS, Alt)"),
        ("a.bin", "Alt", "give it as MESSAGE.FIELD"),
    ):
        with pytest.raises(HeaveInputError, match=message.replace("(", r"\(").replace(")", r"\)")):
            read_heave_record(tmp_path / path, field)
    r = CliRunner().invoke(main, ["heave", "estimate", str(tmp_path / "a.bin"), "--field", "X.y"])
    assert r.exit_code == 2 and "no X message" in r.output


@pytest.mark.slow
def test_csv_with_mapped_columns_units_and_jitter(tmp_path):
    """The issue's cases: 2 ms jitter at 50 Hz (refused with "resample the record" before) is
    resampled and reported; microsecond times with `--time-unit us`, heights in cm positive
    down with `--z-unit cm --z-down`; a 3 s gap is refused naming its time, and accepted with
    `--max-gap 5`."""
    t, z = _sea(duration=120.0, dt=0.02, jitter=0.002)
    p = tmp_path / "log.csv"
    np.savetxt(p, np.column_stack([t * 1e6, -100 * z]), delimiter=",", header="time_us,depth_cm",
               comments="", fmt=["%.0f", "%.4f"])  # fmt: skip
    args = ["heave", "estimate", str(p), "--time-col", "time_us", "--z-col", "depth_cm",
            "--time-unit", "us", "--z-unit", "cm", "--z-down",
            "--out", str(tmp_path / "o")]  # fmt: skip
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    assert "resampled onto a uniform 0.02 s grid" in r.output and "gap" not in r.output
    rec = read_heave_record(p, fmt="csv", time_col="time_us", z_col="depth_cm", time_unit="us",
                            z_unit="cm", z_down=True)  # fmt: skip
    np.testing.assert_allclose(rec.z, np.interp(rec.t, t, z), atol=2e-4)  # cm -> m, sign
    keep = (t < 50.0) | (t > 53.0)
    np.savetxt(p, np.column_stack([t[keep], z[keep]]), delimiter=",", header="t_s,z_m",
               comments="", fmt="%.6f")  # fmt: skip
    r = CliRunner().invoke(main, ["heave", "estimate", str(p), "--out", str(tmp_path / "o2")])
    assert r.exit_code == 2 and "a gap of 3 s after t = 49.9" in r.output
    assert not (tmp_path / "o2").exists()
    r = CliRunner().invoke(main, ["heave", "estimate", str(p), "--max-gap", "5",
                                  "--out", str(tmp_path / "o2")])  # fmt: skip
    assert r.exit_code == 0 and "1 gap(s) filled, longest 3" in r.output, r.output


def test_resampling_fills_gaps_linearly_and_counts_them():
    t = np.concatenate([[0.0, 0.1, 0.2, 0.3], 0.8 + 0.1 * np.arange(18)])  # 0.5 s of 2.5 s
    z = np.arange(t.size, dtype=float)
    tu, zu, rep = resample_uniform(t, z, max_gap=1.0)
    np.testing.assert_allclose(tu, np.arange(26) * 0.1, atol=1e-12)
    np.testing.assert_allclose(zu[3:9], [3, 3.2, 3.4, 3.6, 3.8, 4.0], atol=1e-12)
    assert (rep.gaps, rep.filled, rep.grid) == (1, 4, 26)
    assert rep.longest_gap_s == pytest.approx(0.5)
    assert "4 of 26 samples (15.38 %)" in rep.describe()
    # the same gap in a 1 s record is half of it: refused, not drawn as a straight line
    with pytest.raises(LogInputError, match="50 % of the record's 1 s lies in 1 gaps"):
        resample_uniform(t[:7], z[:7], max_gap=1.0)
    tu, zu, rep = resample_uniform(np.arange(5.0), np.arange(5.0))
    assert not rep.resampled and tu is not None


def test_colour_order_is_explicit_and_checked():
    """OpenCV's BGR frame read as RGB: the red target turns blue and a speck of the sea's blue
    passes as red (the issue saw 22 false circles in 40 frames; here one at 15 m against
    2 m); the expected range rejects it; with order="bgr" the target is found; an unknown
    order is refused."""
    rgb = render(0.1, -0.05, 2.0, (0.02, 0.01, 0.3), Scene(seed=2))
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    det = Detector()
    truth = true_relative_position(0.1, -0.05, 2.0, (0.02, 0.01, 0.3))
    wrong = det.detect(bgr)
    assert not wrong.detected or abs(wrong.range_m - truth[2]) > 1.0
    assert not det.detect(bgr, expected_range=2.0).detected
    d = det.detect(bgr, order="bgr")
    assert d.detected and d.range_m == pytest.approx(truth[2], rel=0.01)
    assert d.as_dict() == det.detect(rgb).as_dict()
    with pytest.raises(VisionInputError, match="colour order 'BGR8'"):
        det.detect(bgr, order="BGR8")


@pytest.mark.slow
def test_the_issues_red_square_is_not_the_circle(tmp_path):
    """`vision render --height 8 --distractor 0.5,0.5,0.1` then `vision detect`: the square was
    accepted (range 6.86 m against 7.9). Now the target is taken, its range within 3 %: at 8 m
    the disc is 7.6 px across, and over 40 renders at 8 m the range's RMS error is 1.7 %
    (coverage measure; 1.8 % from the mask's area, which finds 21 of the 40), so 3 % is
    under two of them."""
    img = render(0.0, 0.0, 8.0, scene=Scene(distractor=(0.5, 0.5, 0.1)))
    d = Detector().detect(img)
    assert d.detected and d.range_m == pytest.approx(8.0, rel=0.03)
    assert abs(d.body_m[0]) < 0.02 and abs(d.body_m[1]) < 0.02
    # a square big enough to be resolved is never the circle, at any turn
    for turn in (0.0, 20.0, 45.0):
        only = Scene(target=__import__("buoyland").vision.TargetDesign(disc=0.0),
                     squares=((0.0, 0.0, 0.1, turn),))  # fmt: skip
        for h in (0.8, 1.5, 3.0):
            assert not Detector().detect(render(0.0, 0.0, h, scene=only)).detected, (turn, h)


@pytest.mark.slow
def test_distractor_set_rates():
    """The labelled set (vision/labelled.py), 12 frames a case: detection rate at least 98 %
    over the frames with the target in view; no false positive on frames with a red square,
    two more red blobs, a clipped target or only a square (issue 16's must-show)."""
    from buoyland.vision.labelled import score

    s = score(per_case=12)
    assert s["all"]["detection_rate"] >= 0.98, s
    for case in ("square", "blobs", "clipped", "square_only", "nominal"):
        assert s[case]["false_positive"] == 0, (case, s[case])
    for case in ("nominal", "square", "blobs", "low_light", "glints"):
        assert s[case]["detection_rate"] == 1.0, (case, s[case])
        assert s[case]["range_error_max"] < 0.03, (case, s[case])


@pytest.mark.slow
def test_the_chroma_condition_sees_through_glare():
    """The added `chroma` condition on the same set: veiling glare no longer lengthens the
    range (measured 2.0 % at worst against 11.6 % with the thesis's ratio condition; 3 %
    allowed here, the other cases' worst with either condition being 2.2 %), every case
    found, no false positive."""
    from buoyland.vision import RedCondition
    from buoyland.vision.labelled import score

    s = score(Detector(condition=RedCondition(kind="chroma", threshold=30.0)), per_case=12)
    assert s["all"]["detection_rate"] == 1.0 and s["all"]["false_positive"] == 0, s["all"]
    assert s["glare"]["range_error_max"] < 0.03, s["glare"]


def _descent(n, fps):
    """A descent from 4 m to 0.6 m over n / fps seconds with drift and attitude motion."""
    for i in range(n):
        t = i / fps
        h = 4.0 - 3.4 * t / (n / fps)
        ne = (0.15 * math.sin(0.3 * t) * h, 0.1 * math.cos(0.2 * t) * h)
        att = (0.05 * math.sin(0.7 * t), 0.04 * math.cos(0.5 * t), 0.3)
        yield render(*ne, h, att, Scene(seed=i)), true_relative_position(*ne, h, att)


@pytest.mark.slow
def test_a_rendered_descent_video_through_vision_detect(tmp_path):
    """A 30 s MP4 (10 fps, BGR as OpenCV writes it) and the same frames as PNG, through
    `vision detect --jsonl`: every frame detected in both; the PNG ranges within 1 % (the
    measured worst is 0.97 %), the MP4's within 3 % (measured 1.6 % with the coverage
    measure; 3.8 % from the mask's area, which mp4v's 4:2:0 chroma and quantisation smear),
    times at 0.1 s steps, an annotated video written."""
    fps, n = 10, 300
    (tmp_path / "png").mkdir()
    w = cv2.VideoWriter(str(tmp_path / "d.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), fps, (752, 480))
    truth = []
    for i, (img, tr) in enumerate(_descent(n, fps)):
        bgr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        w.write(bgr)
        cv2.imwrite(str(tmp_path / "png" / f"f{i:04d}.png"), bgr)
        truth.append(tr)
    w.release()
    truth = np.array(truth)
    for src, tol in (("d.mp4", 0.03), ("png", 0.01)):
        out = tmp_path / f"{src}.jsonl"
        args = ["vision", "detect", str(tmp_path / src), "--jsonl", str(out), "--fps", "10"]
        if src == "d.mp4":
            args += ["--annotate", str(tmp_path / "annotated.mp4")]
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 0, r.output
        recs = [json.loads(line) for line in out.read_text().splitlines()]
        assert len(recs) == n and all(rec["detected"] and rec["accepted"] for rec in recs)
        np.testing.assert_allclose([rec["t_s"] for rec in recs], np.arange(n) / fps, atol=1e-9)
        z = np.array([rec["z_body_m"] for rec in recs])
        assert np.max(np.abs(z / truth[:, 2] - 1)) < tol, src
    cap = cv2.VideoCapture(str(tmp_path / "annotated.mp4"))
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == n
    cap.release()


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_landing_target_messages_on_loopback(tmp_path):
    """`vision detect VIDEO --mavlink udpout:127.0.0.1:PORT`: one LANDING_TARGET per frame,
    decoded by pymavlink, paced at the frame rate (the default for a file to a link: 30
    frames take 2.9 s or more); time_usec on the sender's monotonic clock, 0.1 s apart (the
    frame rate); frame
    MAV_FRAME_BODY_FRD, position_valid 1; x, y, z the frame's detection (to float32) and
    within 5 % of the range of the rendered truth (the MP4 tolerance of the test above);
    distance the slant range; angle_x/angle_y the ray's angles within 1.5 px of the truth."""
    from pymavlink import mavutil

    from buoyland.vision import CASPA_VL
    from buoyland.vision.pipeline import BODY_FROM_CAMERA

    fps, n = 10, 30
    w = cv2.VideoWriter(str(tmp_path / "d.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), fps, (752, 480))
    truth = []
    for img, tr in _descent(n, fps):
        w.write(cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        truth.append(tr)
    w.release()
    port = _free_port()
    rx = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    t0 = time.monotonic_ns() // 1000
    r = CliRunner().invoke(main, ["vision", "detect", str(tmp_path / "d.mp4"), "--json",
                                  "--mavlink", f"udpout:127.0.0.1:{port}"])  # fmt: skip
    t1 = time.monotonic_ns() // 1000
    assert r.exit_code == 0, r.output
    assert t1 - t0 >= 2.9e6 and "pacing the files" in r.output
    msgs = []
    while True:
        m = rx.recv_match(type="LANDING_TARGET", blocking=True, timeout=1.0)
        if m is None:
            break
        msgs.append(m)
    rx.close()
    assert len(msgs) == n
    stamps = np.array([m.time_usec for m in msgs])
    np.testing.assert_array_equal(stamps - stamps[0], np.arange(n) * 100_000)
    assert t0 <= stamps[0] and stamps[-1] <= t1
    recs = [json.loads(line) for line in r.output.splitlines() if line.startswith("{")]
    cam = CASPA_VL
    for m, tr, rec in zip(msgs, truth, recs, strict=True):
        assert m.frame == 12 and m.position_valid == 1 and m.type == 3
        body = np.float32([rec["x_body_m"], rec["y_body_m"], rec["z_body_m"]])
        np.testing.assert_array_equal(np.float32([m.x, m.y, m.z]), body)
        np.testing.assert_allclose([m.x, m.y, m.z], tr, atol=0.05 * tr[2])
        assert m.distance == pytest.approx(float(np.linalg.norm([m.x, m.y, m.z])), rel=1e-6)
        c = BODY_FROM_CAMERA.T @ tr  # the truth in camera axes
        assert m.angle_x == pytest.approx(math.atan(c[0] / c[2]), abs=1.5 / cam.fx)
        assert m.angle_y == pytest.approx(math.atan(c[1] / c[2]), abs=1.5 / cam.fy)
        assert m.size_x == pytest.approx(2 * math.atan(0.05 / c[2]), rel=0.05)


@pytest.mark.slow
def test_heartbeats_at_one_hertz_with_no_target_and_timesync_answered(tmp_path):
    """10 s of sea with the deck out of view (100 frames at 10 fps) to `vision detect
    --mavlink`: a pymavlink listener gets a HEARTBEAT each second on the sender's own timer
    (not with the detections: there are none), from an onboard controller with
    system_status ACTIVE, and a last one saying POWEROFF; no LANDING_TARGET. A TIMESYNC
    request it sends is answered with its ts1 and the sender's clock in tc1. The spacing is
    held to 1.0 +- 0.15 s: the timer is exact, the slack is the scheduler of a loaded
    2-core machine and the listener's own polling."""
    from pymavlink import mavutil

    fps, n = 10, 100
    w = cv2.VideoWriter(str(tmp_path / "sea.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), fps,
                        (752, 480))  # fmt: skip
    for i in range(n):  # the deck 30 m north: nothing red in view
        w.write(cv2.cvtColor(render(30.0, 0.0, 3.0, (0.0, 0.0, 0.0), Scene(seed=i)),
                             cv2.COLOR_RGB2BGR))  # fmt: skip
    w.release()
    port = _free_port()
    rx = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    got: list = []
    done = threading.Event()

    def listen():
        asked = False
        while not done.is_set():
            m = rx.recv_match(blocking=True, timeout=0.05)
            if m is None:
                continue
            got.append((time.monotonic(), m))
            if m.get_type() == "HEARTBEAT" and not asked and len(got) > 2:
                rx.mav.timesync_send(0, 123_456_789)
                asked = True

    th = threading.Thread(target=listen, daemon=True)
    th.start()
    r = CliRunner().invoke(main, ["vision", "detect", str(tmp_path / "sea.mp4"),
                                  "--mavlink", f"udpout:127.0.0.1:{port}"])  # fmt: skip
    time.sleep(0.3)
    done.set()
    th.join(2.0)
    rx.close()
    assert r.exit_code == 0, r.output
    beats = [(t, m) for t, m in got if m.get_type() == "HEARTBEAT"]
    assert not [m for _, m in got if m.get_type() == "LANDING_TARGET"]
    assert len(beats) >= 11  # 10 s of frames, then the POWEROFF
    assert all(m.type == 18 and m.autopilot == 8 for _, m in beats)
    assert beats[-1][1].system_status == 8
    active = [t for t, m in beats if m.system_status == 4]
    assert len(active) >= 9
    gaps = np.diff([t for t, m in beats[:-1]])
    assert np.all(np.abs(gaps - 1.0) < 0.15), gaps
    sync = [m for _, m in got if m.get_type() == "TIMESYNC"]
    assert len(sync) == 1 and sync[0].ts1 == 123_456_789
    assert abs(sync[0].tc1 / 1e9 - time.monotonic()) < 15.0  # the sender's monotonic clock


@pytest.mark.slow
def test_simulate_batch_flies_each_seed_as_simulate_does():
    """Two seeds of the mission in one batch (BKS, perfect state): every time series of each
    vehicle bit-identical to `simulate` with that seed alone (each vehicle has its own hover
    trim: the drawn temperature sets the density), to the touchdown step; in that last
    sample a vehicle flown alone logs the reference and commands of the step before (its
    loop has ended), one in a batch those of the step; the tables for pandas."""
    import buoyland

    runs = buoyland.simulate_batch(seeds=[3, 5], controller="bks", estimator="perfect")
    assert len(runs) == 2 and "BatchResult mission bks, 2 vehicles" in repr(runs)
    for k, seed in enumerate((3, 5)):
        alone = buoyland.simulate(seed=seed, controller="bks", estimator="perfect")
        assert runs[k].summary["figures"] == alone.summary["figures"]
        got = runs[k].timeseries
        assert len(got["t"]) == len(alone.timeseries["t"])
        for name, col in alone.timeseries.items():
            np.testing.assert_array_equal(got[name][:-1], col[:-1], err_msg=name)
        for name in ("t", "x", "y", "z", "u", "v", "w", "phi", "theta", "psi", "platform_height"):
            assert got[name][-1] == alone.timeseries[name][-1], name
    df = runs.summary_pandas()
    assert list(df["seed"]) == [3, 5] and "figures.ZDTD_mps" in df.columns
    assert df["drawn_conditions.wind_mps"].between(0, 8).all()
    assert df["event_time_s"].dtype == float and df["outcome"].dtype == "string"
    one = runs[0].summary_pandas()
    assert one.shape[0] == 1 and list(one.columns) == list(df.columns)
    long = runs.timeseries_pandas()
    assert len(long) == sum(len(r.timeseries["t"]) for r in runs)
    assert long.attrs["units"]["vd"] == "m/s" and long.attrs["units"]["phi_est"] == "rad"
    assert runs[0].timeseries_pandas().shape[0] == len(runs[0].timeseries["t"])
    table = runs[0].to_arrow()
    assert table.schema.field("t").metadata == {b"unit": b"s"}
    assert table.schema.field("F1").metadata == {b"unit": b"N"}
    with pytest.warns(DeprecationWarning, match="summary_pandas"):
        runs.to_pandas()
    fig = runs[0].plot()
    assert type(fig).__name__ == "Figure" and len(fig.axes) >= 6  # 3 or 4 rows of 2
    fig = runs.plot()
    assert type(fig).__name__ == "Figure" and len(fig.axes) == 6
    assert len(fig.axes[2].lines) == 2 + 1  # the two vehicles' altitudes and the reference
    assert repr(runs[0]).startswith("<SimulationResult mission bks seed 3: landed at")


def test_vision_detect_sources_and_refusals(tmp_path):
    """A folder of frames with --fps gets times and the integrity monitor; nothing to read,
    a camera that does not open, a missing video, PX4's frame without a position and an
    unwritable annotated video: exit 2 with the rule, no traceback."""
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(3):
        img = render(0.0, 0.01 * i, 1.5, scene=Scene(seed=i))
        cv2.imwrite(str(folder / f"f{i}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    r = CliRunner().invoke(main, ["vision", "detect", str(folder), "--fps", "20", "--json"])
    assert r.exit_code == 0, r.output
    recs = [json.loads(line) for line in r.output.splitlines()]
    assert [rec["t_s"] for rec in recs] == [0.0, 0.05, 0.1]
    assert all(rec["accepted"] and rec["integrity"]["speed_ok"] for rec in recs)
    for args, message in (
        ([], "give SOURCES"),
        (["--camera", "97"], "camera 97: cannot be opened"),
        ([str(tmp_path / "none.mp4")], "none.mp4: no such file"),
        ([str(folder), "--mavlink", "udpout:127.0.0.1:9", "--mavlink-frame", "local_ned"],
         "needs --attitude and --position"),
        ([str(folder), "--annotate", "/proc/buoyland.mp4"], "cannot write there"),
        ([str(tmp_path)], "a folder without images"),
    ):  # fmt: skip
        r = CliRunner().invoke(main, ["vision", "detect", *args])
        assert r.exit_code == 2 and message in r.output and "Traceback" not in r.output, args


def _quaternion(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)  # fmt: skip


def _detect_with_log_to_mavlink(folder, log):
    """`vision detect FOLDER --fps 10 --json --log LOG --log-start 100 --mavlink udpout:...
    --mavlink-frame local_ned` to a loopback port: its JSON records and the LANDING_TARGET
    messages that arrived."""
    from pymavlink import mavutil

    port = _free_port()
    rx = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    r = CliRunner().invoke(main, ["vision", "detect", str(folder), "--fps", "10", "--json",
                                  "--log", str(log), "--log-start", "100",
                                  "--mavlink", f"udpout:127.0.0.1:{port}",
                                  "--mavlink-frame", "local_ned", "--no-realtime"])  # fmt: skip
    assert r.exit_code == 0, r.output
    recs = [json.loads(line) for line in r.output.splitlines() if line.startswith("{")]
    msgs = []
    while (m := rx.recv_match(type="LANDING_TARGET", blocking=True, timeout=1.0)) is not None:
        msgs.append(m)
    rx.close()
    return recs, msgs


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["ulog", "dataflash"])
def test_vision_detect_takes_the_attitude_from_a_flight_log(tmp_path, kind):
    """Frames of a 3 s manoeuvre (roll to 6 deg, yaw through 170..190 deg across the +-180
    wrap) with `--log`: each frame's attitude is the log's at its time (PX4 quaternion
    vehicle_attitude.q, or DataFlash ATT in degrees), so the NED relative position of Eq. 5-13
    is the truth within 3 % of the height (the detection's range error at 6 deg of tilt
    reaches 2.1 %); with `--mavlink-frame local_ned` the message is
    the logged local position plus that offset (the target's point in PX4's local frame)."""

    def pose(t):
        att = (0.1 * math.sin(2.0 * t), 0.06 * math.cos(1.5 * t), math.radians(170 + 6.7 * t))
        return (0.3 * math.sin(t), -0.2 * t, 2.5 - 0.3 * t), att  # north, east, height

    log_t = 100.0 + np.arange(0.0, 3.5, 0.02)  # 50 Hz from log time 100 s
    atts = np.array([pose(t - 100.0)[1] for t in log_t])
    plat = np.array([5.0, -3.0, -1.2])  # the deck centre in the local frame (NED, m)
    pos = np.array([plat + [p[0], p[1], -p[2]] for p, _ in (pose(t - 100.0) for t in log_t)])
    path = tmp_path / ("f.ulg" if kind == "ulog" else "f.bin")
    if kind == "ulog":
        write_ulog_topics(path, {
            "vehicle_attitude": (["q[4]"], log_t, np.array([_quaternion(*a) for a in atts])),
            "vehicle_local_position": (["x", "y", "z"], log_t, pos),
        })  # fmt: skip
    else:
        write_dataflash_messages(path, {
            "ATT": (["Roll", "Pitch", "Yaw"], log_t,
                    np.degrees(atts) * [1, 1, 0] + [0, 0, 1] * (np.degrees(atts) % 360)),
            "XKF1": (["PN", "PE", "PD"], log_t, pos),
        })  # fmt: skip
    folder = tmp_path / "frames"
    folder.mkdir()
    truth = []
    for i in range(30):
        (n, e, h), att = pose(i / 10)
        img = render(n, e, h, att, Scene(seed=i))
        cv2.imwrite(str(folder / f"f{i:02d}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        truth.append(((n, e, h), att))
    recs, msgs = _detect_with_log_to_mavlink(folder, path)
    assert len(recs) == 30 and len(msgs) == 30
    for rec, ((n, e, h), att), m in zip(recs, truth, msgs, strict=True):
        got = np.unwrap([att[2], rec["attitude_rad"][2]])
        np.testing.assert_allclose(rec["attitude_rad"][:2], att[:2], atol=2e-3)
        assert got[1] == pytest.approx(got[0], abs=2e-3)
        np.testing.assert_allclose(rec["ned_m"], [-n, -e, h], atol=0.03 * h)
        assert m.frame == 1 and m.position_valid == 1
        np.testing.assert_allclose([m.x, m.y, m.z],
                                   np.array(rec["position_m"]) + rec["ned_m"], atol=1e-5)
        np.testing.assert_allclose([m.x, m.y, m.z], plat, atol=0.03 * h)  # the deck centre


@pytest.mark.slow
def test_a_nan_attitude_never_reaches_the_autopilot(tmp_path):
    """Issue 39: with a log whose roll is NaN for 1 s, `vision detect --log --mavlink
    --mavlink-frame local_ned` sent LANDING_TARGET with x, y, z = NaN and position_valid 1,
    and the JSON lines said `accepted: true` (and np.unwrap carried the NaN into every later
    frame). Now the 11 frames the NaN stretch touches (log times 101.0..102.0 s, between
    samples at 100.94 and 102.06 s) are refused (accepted false, the reason named) and not
    sent; the other 19 are sent, every field finite."""

    log_t = 100.0 + np.arange(0.0, 3.5, 0.02)
    roll = np.where((log_t >= 100.95) & (log_t < 102.05), np.nan, 0.0)
    pos = np.tile([5.0, -3.0, -3.7], (log_t.size, 1))
    path = tmp_path / "f.bin"
    write_dataflash_messages(path, {
        "ATT": (["Roll", "Pitch", "Yaw"], log_t, np.column_stack([roll, 0 * roll, 0 * roll])),
        "XKF1": (["PN", "PE", "PD"], log_t, pos),
    })  # fmt: skip
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(30):
        img = render(0.1, -0.1, 2.5, (0.0, 0.0, 0.0), Scene(seed=i))
        cv2.imwrite(str(folder / f"f{i:02d}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    recs, msgs = _detect_with_log_to_mavlink(folder, path)
    refused = [rec["frame"] for rec in recs if rec["accepted"] is False]
    assert refused == list(range(10, 21))
    assert all("attitude is not finite" in recs[i]["refused"] for i in refused)
    assert len(msgs) == 19
    for m in msgs:
        assert np.all(np.isfinite([m.x, m.y, m.z, m.distance, m.angle_x, m.angle_y]))


@pytest.mark.parametrize("args", [["--attitude", "nan,0,0", "--position", "0,0,0"],
                                  ["--attitude", "0,0,0", "--position", "0,inf,0"],
                                  ["--target-diameter", "1e308"]])  # fmt: skip
def test_non_finite_command_line_numbers_are_refused(tmp_path, args):
    """Issue 39: `--attitude nan,0,0`, `--position nan,0,0` and `--target-diameter 1e308`
    sent NaN (or an infinite distance) as a valid LANDING_TARGET. They are refused, exit 2,
    the option named."""
    img = render(0.0, 0.0, 2.0, (0.0, 0.0, 0.0), Scene(seed=0))
    cv2.imwrite(str(tmp_path / "f.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    r = CliRunner().invoke(main, ["vision", "detect", str(tmp_path / "f.png"), *args,
                                  "--mavlink", "udpout:127.0.0.1:9",
                                  "--mavlink-frame", "local_ned"])  # fmt: skip
    assert r.exit_code == 2 and "Traceback" not in r.output, r.output
    assert args[0] in r.output or args[2] in r.output
