"""The detector on frames as real encoders write them (4:2:0 chroma: H.264 at two
qualities, MJPG, mp4v) and among near-red look-alikes: the corpus of
:mod:`buoyland.vision.corpus`, made at test time, and the issue's own cases."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from buoyland.cli import main
from buoyland.vision import Detector
from buoyland.vision.corpus import CODECS, LOOK_ALIKES, SEA_GREEN, corpus_frames, score_corpus
from buoyland.vision.pipeline import blob_hue, find_blobs, red_mask

pytest.importorskip("av")


@pytest.fixture(scope="module")
def scores():
    return {"best": score_corpus(Detector(), per_case=8),
            "thesis": score_corpus(Detector.thesis(), per_case=8)}  # fmt: skip


@pytest.mark.slow
def test_the_corpus_through_every_codec(scores) -> None:
    """40 target frames and 48 without one per codec (8 a case). The issue's bars: at least
    97 % of the target frames found, no false detection on any look-alike, square, glare or
    empty frame, centres within 1.5 px and ranges within 3 %. Measured at 12 a case: all
    found, none false, centres within 0.45 px, ranges within 2.6 % (H.264 CRF 28 in low
    light the worst)."""
    for codec in CODECS:
        a = scores["best"][codec]["all"]
        assert a["with_target"] == 40 and a["frames"] == 88
        assert a["found"] >= 0.97 * a["with_target"], (codec, scores["best"][codec])
        assert a["false"] == 0, (codec, scores["best"][codec])
        assert a["centre_px_max"] <= 1.5 and a["range_error_max"] <= 0.03, (codec, a)


@pytest.mark.slow
def test_the_thesis_tests_fail_where_the_issue_said(scores) -> None:
    """The thesis's tests on the same corpus (kept as `--tests thesis`): Eq. 5-12's
    perimeter test loses the sharp disc through every codec (measured 3-6 of 12 found), and
    with no hue limit the orange and brown discs are taken on lossless frames (12 of 24)."""
    thesis = scores["thesis"]
    for codec in ("h264_hi", "mjpg", "mp4v"):
        plain = thesis[codec]["plain"]
        assert plain["found"] <= 0.75 * plain["with_target"], (codec, plain)
    assert thesis["png"]["orange"]["false"] + thesis["png"]["brown"]["false"] >= 4


def test_a_candidates_hue_is_its_median() -> None:
    """blob_hue on rendered discs: the target's red (205, 25, 30) within 3 deg of red, the
    look-alikes at their own hue within 2 deg: orange 28.7, pink 30.0 (on the other side),
    brown 25.0 (hue of the RGB hexcone)."""
    from buoyland.vision import Scene, TargetDesign, render

    want = {"orange": 28.7, "pink": 30.0, "brown": 25.0}
    for name, rgb in LOOK_ALIKES.items():
        img = render(0.0, 0.0, 1.5, scene=Scene(target=TargetDesign(disc=0.0), deck_radius=2,
                                                painted=((0.0, 0.4, 0.15, rgb),)))  # fmt: skip
        m = red_mask(img)
        if name == "pink":  # the ratio test itself refuses pink: R < 1.8 B
            assert not find_blobs(m, 12)
            m = (np.abs(img.astype(int) - rgb).sum(axis=2) < 40).astype(np.uint8)
        b = find_blobs(m, 12)[0]
        assert blob_hue(img, m, b) == pytest.approx(want[name], abs=2.0), name
    img = render(0.0, 0.0, 1.5)
    m = red_mask(img)
    assert blob_hue(img, m, find_blobs(m, 12)[0]) < 3.0


def _disc_video(path, radius, n=40, colour=(220, 20, 30)):
    """The issue's case: a plain disc on a uniform sea-green deck, sharp edges (drawn at 4x
    and reduced), moving about the frame, written as MJPG AVI by OpenCV."""
    rng = np.random.default_rng(0)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (752, 480))
    for _ in range(n):
        big = np.empty((480 * 4, 752 * 4, 3), np.uint8)
        big[:] = SEA_GREEN
        cx, cy = 376 + rng.uniform(-150, 150), 240 + rng.uniform(-100, 100)
        cv2.circle(big, (int(4 * cx), int(4 * cy)), 4 * radius, colour, -1)
        img = cv2.resize(big, (752, 480), interpolation=cv2.INTER_AREA)
        w.write(cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    w.release()


@pytest.mark.slow
def test_the_issues_mjpg_disc_and_orange_disc(tmp_path) -> None:
    """`vision detect` on the issue's MJPG AVI of a 60 px-radius red disc on a sea-green deck:
    40 of 40 found (0 of 40 before), diameter within 2 % of 120 px; the same video of an
    orange disc (250, 130, 20): nothing found, with --fps and without (8 false before)."""
    red, orange = tmp_path / "red.avi", tmp_path / "orange.avi"
    _disc_video(red, 60)
    _disc_video(orange, 60, colour=LOOK_ALIKES["orange"])
    out = tmp_path / "red.jsonl"
    r = CliRunner().invoke(main, ["vision", "detect", str(red), "--jsonl", str(out)])
    assert r.exit_code == 0, r.output
    recs = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(recs) == 40 and all(rec["detected"] for rec in recs)
    np.testing.assert_allclose([rec["diameter_px"] for rec in recs], 120.0, rtol=0.02)
    for extra in ([], ["--fps", "10"]):
        out = tmp_path / "orange.jsonl"
        r = CliRunner().invoke(main, ["vision", "detect", str(orange), "--jsonl", str(out),
                                      *extra])  # fmt: skip
        assert r.exit_code == 0, r.output
        recs = [json.loads(line) for line in out.read_text().splitlines()]
        assert len(recs) == 40 and not any(rec["detected"] for rec in recs), extra
    r = CliRunner().invoke(main, ["vision", "detect", str(red), "--tests", "thesis",
                                  "--jsonl", str(out)])  # fmt: skip
    found = sum(json.loads(line)["detected"] for line in out.read_text().splitlines())
    assert r.exit_code == 0 and found <= 4  # the thesis's perimeter test, kept as an option


def test_the_corpus_is_the_same_on_every_call() -> None:
    a, b = corpus_frames(2, seed=3), corpus_frames(2, seed=3)
    assert len(a) == 2 * 11
    assert all(np.array_equal(x.image, y.image) for x, y in zip(a, b, strict=True))


def _red_shape(sides: int, radius: float, turn: float, cx: float, cy: float) -> np.ndarray:
    """A red regular polygon of ``sides`` (0: a disc) of circumradius ``radius`` px on a
    sea-green frame, drawn at 4x and reduced (sharp, anti-aliased edges)."""
    big = np.empty((480 * 4, 752 * 4, 3), np.uint8)
    big[:] = SEA_GREEN
    if sides == 0:
        cv2.circle(big, (int(4 * cx), int(4 * cy)), int(4 * radius), (220, 20, 30), -1)
    else:
        ang = turn + np.arange(sides) * 2 * np.pi / sides
        pts = np.stack([4 * (cx + radius * np.cos(ang)), 4 * (cy + radius * np.sin(ang))], 1)
        cv2.fillPoly(big, [pts.astype(np.int32)], (220, 20, 30))
    return cv2.resize(big, (752, 480), interpolation=cv2.INTER_AREA)


@pytest.mark.slow
@pytest.mark.parametrize("codec", ["png", "h264_lo", "mjpg"])
def test_a_red_regular_polygon_is_not_the_target(codec, tmp_path) -> None:
    """A lone red pentagon, hexagon or octagon of the target's red, 20-40 px in radius, any
    turn, anywhere, is refused, as the square is, as rendered, through H.264 at CRF 28 and
    through MJPG; discs drawn the same way at the same sizes are all found. (The hexagon and
    octagon were accepted before: their outline is within 0.06 and 0.03 of the radius from an
    ellipse, inside the disc's allowance for a codec's jagged edge; their corners put that
    error in one harmonic, a disc's is spread, ``CORNER_COHERENCE``.)"""
    from buoyland.vision.corpus import decode, encode

    rng = np.random.default_rng(5)
    kinds = [0, 5, 6, 8] * 6
    images = [_red_shape(k, rng.uniform(20, 40), rng.uniform(0, 2 * np.pi),
                         rng.uniform(200, 550), rng.uniform(150, 330)) for k in kinds]  # fmt: skip
    if codec != "png":
        path = tmp_path / ("v.avi" if codec == "mjpg" else "v.mp4")
        encode(images, path, codec)
        images = decode(path)
    det = Detector()
    pairs = list(zip(kinds, (det.detect(im).detected for im in images), strict=True))
    assert all(f for k, f in pairs if k == 0), pairs
    assert not any(f for k, f in pairs if k != 0), pairs
