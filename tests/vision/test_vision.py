"""Vision (chapter 5): detection, relative position, integrity, near/far target, renderer."""

import math

import cv2
import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from buoyland.cli import main
from buoyland.vision import (
    CASPA_VL,
    Detector,
    IntegrityMonitor,
    PinholeCamera,
    RedCondition,
    Scene,
    TargetDesign,
    VisionInputError,
    check_image,
    find_blobs,
    red_mask,
    relative_position,
    render,
    true_relative_position,
)


def test_caspa_camera_model():
    """Section 5-5: 3.6 mm lens, 6 um pixels: f = 600 px; 752 px across: 64.1 deg field of view."""
    assert CASPA_VL.fx == pytest.approx(600.0)
    assert CASPA_VL.fov_deg[0] == pytest.approx(math.degrees(2 * math.atan(376 / 600)), rel=1e-12)
    k = np.array([[600.0, 0, 375.5], [0, 600.0, 239.5], [0, 0, 1]])
    assert PinholeCamera.from_matrix(k, 752, 480) == CASPA_VL


def test_range_and_position_equations():
    """Eq. 5-7: z = f d_real / d_px (600 px x 0.10 m / 60 px = 1 m); Eq. 5-8: x = z (x_p - x_o) / f;
    camera x (columns) is body y, camera y (rows) is body -x."""
    rel = relative_position((375.5 + 120, 239.5 - 60), 60.0, 0.10)
    assert rel.range == pytest.approx(1.0)
    np.testing.assert_allclose(rel.camera, [0.2, -0.1, 1.0])
    np.testing.assert_allclose(rel.body, [0.1, 0.2, 1.0])


def test_red_conditions_on_pixels():
    """The three red conditions of Section 5-1-2 and HSV accept red and reject white, grey, blue
    and dark red below the minimum."""
    row = [[205, 25, 30], [255, 250, 240], [150, 150, 145], [30, 60, 150], [40, 5, 5]]
    px = np.array([row, row], np.uint8)  # the pipeline needs at least 2 x 2 pixels
    conditions = (
        RedCondition("ratio", 1.8),
        RedCondition("sum", 0.9),
        RedCondition("distance", 150.0),
        RedCondition("hsv"),
    )
    for cond in conditions:
        m = red_mask(px, cond)[0]
        assert m[0] == 1 and m[1] == 0 and m[2] == 0 and m[3] == 0, cond.kind
    assert red_mask(px, RedCondition("ratio", 1.8))[0, 4] == 0  # darker than min_red


def test_blob_properties_of_a_drawn_disc():
    """A disc of radius 40 px: area near pi 40^2 (Eq. 5-9 diameter 80 px), extent 81 px (Eq.
    5-10, pixel-centred), centre at its centre (Eq. 5-11), roundness near 0 (Eq. 5-12); a square
    of the same area scores clearly higher."""
    mask = np.zeros((200, 300), np.uint8)
    cv2.circle(mask, (150, 100), 40, 1, -1)
    (b,) = find_blobs(mask)
    assert b.diameter_area == pytest.approx(80.0, rel=0.01)
    assert b.diameter_extent == 81
    assert b.center == pytest.approx((150.0, 100.0))
    assert b.roundness_rel < 0.05
    sq = np.zeros((200, 300), np.uint8)
    sq[60:131, 100:171] = 1
    assert find_blobs(sq)[0].roundness_rel > 0.1


@pytest.fixture(scope="module")
def accuracy_table():
    """Rendered frames with known geometry: range and horizontal errors against height."""
    det = Detector()
    rows = []
    for h in (0.3, 0.5, 0.8, 1.0, 1.5, 2.0, 3.0):
        for k, off in enumerate(((0.0, 0.0), (0.06 * h, -0.09 * h))):
            att = (0.03, -0.02, 0.5) if k else (0.0, 0.0, 0.0)
            img = render(off[0], off[1], h, att, Scene(seed=int(h * 10) + k))
            d = det.detect(img)
            truth = true_relative_position(off[0], off[1], h, att)
            rows.append(
                (
                    h,
                    d.detected,
                    abs(d.range_m - truth[2]),
                    np.abs(np.array(d.body_m[:2]) - truth[:2]).max(),
                )
            )
    return rows


@pytest.mark.slow
def test_centimetre_accuracy_below_one_metre(accuracy_table):
    """Table 5-1's finding with a 10 cm circle: centimetre accuracy below 1 m. Here range and
    horizontal errors stay under 5 mm up to 1 m and under 3 cm up to 3 m (20 px diameter, where
    a pixel of the diameter is 5 % of the range)."""
    for h, detected, e_range, e_horiz in accuracy_table:
        assert detected
        if h <= 1.0:
            assert e_range < 0.005 and e_horiz < 0.005, h
        else:
            assert e_range < 0.03 and e_horiz < 0.03, h


def test_near_far_target_uses_the_right_feature():
    """Section 2-3's target: the disc when near (the ring cut by the image), the ring when far;
    at 30 m the ring (20 px) gives the range within 0.5 % and the horizontal position within
    3 cm."""
    t = TargetDesign.near_far()
    det = Detector(target=t)
    att = (0.04, -0.03, 0.2)
    for h, feature, tol in (
        (0.4, "disc", 0.01),
        (1.2, "disc", 0.02),
        (6.0, "ring", 0.05),
        (30.0, "ring", 0.15),
    ):
        off = (0.05 * h, -0.04 * h)
        d = det.detect(render(off[0], off[1], h, att, Scene(target=t, seed=3)), attitude=att)
        truth = true_relative_position(off[0], off[1], h, att)
        assert d.detected and d.feature == feature, (h, d.feature)
        assert abs(d.range_m - truth[2]) < tol * max(1.0, h / 5), h
        if h == 30.0:
            assert abs(d.range_m - truth[2]) / truth[2] < 0.005
            assert np.abs(np.array(d.body_m[:2]) - truth[:2]).max() < 0.03
        # Eq. 5-13: the NED relative position is the truth rotated back
        np.testing.assert_allclose(d.ned_m, [-off[0], -off[1], h], atol=max(0.01, 0.01 * h))


def test_integrity_rejects_false_blobs_and_missing_target():
    """Section 5-3: sun glint is not red; a red square beside the target (larger than it) fails
    the roundness test and the target is still found; a frame without the target, or with only
    the square, gives no measurement."""
    det = Detector()
    scene = Scene(seed=4, glints=8, distractor=(0.35, 0.25, 0.15), deck_radius=0.6)
    d = det.detect(render(0.0, 0.0, 1.2, scene=scene))
    assert d.detected and d.range_m == pytest.approx(1.2, abs=0.01)
    assert d.flags["rejected"] >= 1
    only_square = Scene(seed=4, target=TargetDesign(disc=0.0), distractor=(0.0, 0.0, 0.2))
    assert not det.detect(render(0.0, 0.0, 1.0, scene=only_square)).detected
    glint_sea = Scene(seed=5, glints=12, deck_radius=0.0, target=TargetDesign(disc=0.0))
    assert not det.detect(render(0.0, 0.0, 2.0, scene=glint_sea)).detected
    assert not det.detect(render(5.0, 5.0, 1.0, scene=Scene(seed=6))).detected  # out of view


@pytest.mark.slow
def test_integrity_speed_check_and_target_lost():
    """Fig. 5-2: a jump faster than the airframe can fly is rejected; N consecutive frames
    without a measurement declare the target lost (Section 2-3), and a new fix clears it."""
    det = Detector()
    mon = IntegrityMonitor(max_speed=5.0, lost_after=3)
    assert mon.update(0.0, det.detect(render(0.0, 0.0, 1.0, scene=Scene(seed=1))))
    assert not mon.update(0.1, det.detect(render(0.0, 0.9, 1.0, scene=Scene(seed=1))))  # 9 m/s
    assert mon.update(0.2, det.detect(render(0.0, 0.05, 1.0, scene=Scene(seed=1))))
    empty = det.detect(render(9.0, 9.0, 1.0, scene=Scene(seed=1)))
    for k in range(3):
        mon.update(0.3 + 0.1 * k, empty)
    assert mon.lost
    assert mon.update(0.7, det.detect(render(0.0, 0.0, 1.0, scene=Scene(seed=1)))) and not mon.lost


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 120), st.integers(2, 120), st.sampled_from([3, 4]), st.data())
def test_pipeline_never_raises_on_accepted_images(h, w, c, data):
    """Property: on any uint8 H x W x 3 (or 4) image, detection returns a result, never raises."""
    img = data.draw(arrays(np.uint8, (h, w, c)))
    d = Detector(min_area=1.0).detect(img)
    assert isinstance(d.detected, bool)


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from([np.uint16, np.float32, np.int8, np.float64]),
    st.integers(2, 30),
    st.integers(2, 30),
)
def test_pipeline_rejects_other_types_with_its_own_error(dtype, h, w):
    """Property: other pixel types, grayscale and empty images are refused with VisionInputError."""
    with pytest.raises(VisionInputError):
        check_image(np.zeros((h, w, 3), dtype=dtype))
    with pytest.raises(VisionInputError, match="grayscale"):
        check_image(np.zeros((h, w), np.uint8))
    with pytest.raises(VisionInputError):
        check_image(np.zeros((0, w, 3), np.uint8))


def test_cli_detect_processes_good_files_and_reports_bad(tmp_path):
    """A grayscale, a 16-bit, a non-image and a missing file are each reported; the good frame is
    still processed; exit status 2."""
    good = tmp_path / "good.png"
    cv2.imwrite(
        str(good), cv2.cvtColor(render(0.1, 0.0, 1.0, scene=Scene(seed=1)), cv2.COLOR_RGB2BGR)
    )
    gray = tmp_path / "gray.png"
    cv2.imwrite(str(gray), np.zeros((50, 50), np.uint8))
    deep = tmp_path / "deep.png"
    cv2.imwrite(str(deep), np.zeros((50, 50, 3), np.uint16))
    text = tmp_path / "notes.png"
    text.write_text("not an image")
    files = [str(good), str(gray), str(deep), str(text), str(tmp_path / "missing.png")]
    args = ["vision", "detect", *files, "--json", "--annotate", str(tmp_path / "ann")]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2
    assert '"detected": true' in r.output
    reasons = (
        ("gray.png", "grayscale"),
        ("deep.png", "uint16"),
        ("notes.png", "not an image"),
        ("missing.png", "no such file"),
    )
    for name, why in reasons:
        assert name in r.output and why in r.output, name
    assert (tmp_path / "ann" / "good_annotated.png").exists()
    r = CliRunner().invoke(main, ["vision", "detect", str(good)])
    assert r.exit_code == 0 and "range 1.00" in r.output


def test_cli_render(tmp_path):
    out = tmp_path / "f.png"
    args = ["vision", "render", "--out", str(out), "--height", "2", "--offset", "0.1,0.2"]
    r = CliRunner().invoke(main, [*args, "--attitude", "2,-3,10", "--near-far"])
    assert r.exit_code == 0 and out.exists() and "truth" in r.output


def test_image_in_the_loop_camera_matches_the_measurement_model():
    """sensors.camera_model = "image": the frame rendered from the true pose and run through the
    pipeline gives the relative position of the measurement model (Eq. 3-50) within 2 cm at 5 m."""
    from buoyland.config import Config, with_overrides
    from buoyland.plant.layout import NX
    from buoyland.plant.params import hover_state, pack_plant_params
    from buoyland.sensors import SensorSuite

    x = hover_state(Config(), 0.4, -0.3, 5.0)[None].copy()
    x[0, 6:9] = (0.03, -0.02, 0.4)
    out = []
    for model in ("model", "image"):
        cfg = with_overrides(Config(), {"sensors.camera_model": model})
        s = SensorSuite(cfg, 1, np.array([1]))
        s.measure(x, np.zeros((1, 4)), pack_plant_params(cfg, 1), 0.0, 0, np.zeros((1, 6, NX)))
        out.append(s._cam_now[0].copy())
    assert out[1][3] == 1.0
    np.testing.assert_allclose(out[1][:3], out[0][:3], atol=0.02)


def test_resized_frames_and_bad_cameras():
    """Issue 18, item 7: a frame resized 2x read with the camera of the original size gave
    half the range (0.744 m for 1.496 m). The detector now scales the intrinsics to the frame
    (same aspect, within 1 %) and finds the same range to 2 %; a frame of another aspect gives
    no detection (flag `image_size`), never a wrong position; a camera with fx = 0 or NaN, a
    negative width or a malformed distortion is refused where it is built."""
    det = Detector()
    img = render(0.0, 0.0, 1.5, scene=Scene(seed=2))
    base = det.detect(img)
    assert base.detected
    big = cv2.resize(img, (img.shape[1] * 2, img.shape[0] * 2), interpolation=cv2.INTER_LINEAR)
    scaled = det.detect(big)
    assert scaled.detected
    assert scaled.range_m == pytest.approx(base.range_m, rel=0.02)
    wide = cv2.resize(img, (img.shape[1] * 2, img.shape[0]))
    other = det.detect(wide)
    assert not other.detected and other.flags["image_size"] is False
    cam = det.camera
    for kwargs in ({"fx": 0.0}, {"fx": float("nan")}, {"width": -640},
                   {"distortion": (0.1, 0.2, 0.3)}, {"cy": float("inf")}):  # fmt: skip
        args = {"width": cam.width, "height": cam.height, "fx": cam.fx, "fy": cam.fy,
                "cx": cam.cx, "cy": cam.cy, **kwargs}  # fmt: skip
        with pytest.raises(VisionInputError, match="camera"):
            PinholeCamera(**args)


def test_cli_camera_file_with_a_malformed_distortion_exits_2(tmp_path):
    """Issue 18: `vision detect --camera` with a malformed `distortion` ended in a cv2.error
    traceback; it is refused with the file and the rule, exit 2."""
    from click.testing import CliRunner

    from buoyland.cli import main

    frame = tmp_path / "f.png"
    assert CliRunner().invoke(main, ["vision", "render", "--out", str(frame)]).exit_code == 0
    for distortion in ("[0.1, 0.2, 0.3]", '[0.1, "a"]'):
        cam = tmp_path / "cam.toml"
        cam.write_text("width = 752\nheight = 480\nfx = 400\nfy = 400\ncx = 376\ncy = 240\n"
                       f"distortion = {distortion}\n")  # fmt: skip
        r = CliRunner().invoke(main, ["vision", "detect", str(frame), "--camera", str(cam)])
        assert r.exit_code == 2 and "cam.toml" in r.output and "distortion" in r.output
        assert "Traceback" not in r.output
