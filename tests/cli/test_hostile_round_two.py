"""Issue 39's hostile inputs that ended in a traceback: each is now exit 2 with the option and
its rule named, and nothing written."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from buoyland.cli import main


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    from buoyland.field.heave_records import write_example

    path = tmp_path_factory.mktemp("rec") / "heave.csv"
    write_example(path, peak_period=10.0, seed=0)
    return path


@pytest.mark.parametrize(
    "args, message",
    [
        (["heave", "estimate", "{rec}", "--noise", "1e155"], "--noise"),  # OverflowError
        (["heave", "predict", "{rec}", "--noise", "1e155"], "--noise"),
        (["heave", "estimate", "{rec}", "--noise", "1e-300"], "--noise"),  # its square is 0
        (["vision", "detect", "--camera", "99999999999999999999"], "--camera"),  # C int
    ],
    ids=lambda a: " ".join(a) if isinstance(a, list) else a,
)
def test_out_of_range_numbers_are_refused(record, tmp_path, args, message):
    args = [a.replace("{rec}", str(record)) for a in args]
    r = CliRunner().invoke(main, [*args, *(["--out", str(tmp_path / "o")]
                                           if args[0] == "heave" else [])])  # fmt: skip
    assert r.exit_code == 2, r.output
    assert message in r.output and "Traceback" not in r.output
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "body, rule",
    [
        ('width = 752\nheight = 480\nfx = "470"\nfy = 470.0\ncx = 376.0\ncy = 240.0',
         "fx: must be a finite number"),  # a string was converted
        ("width = true\nheight = 480\nfx = 470.0\nfy = 470.0\ncx = 376.0\ncy = 240.0",
         "width: must be a whole number"),  # reported as "got 1"
        ("width = 752\nheight = 480\nfx = 470.0\nfy = 470.0\ncx = 376.0\ncy = 240.0\n"
         "focal = 4.0", "unknown key 'focal'"),  # ignored
        ("width = 752\nheight = 480\nfx = nan\nfy = 470.0\ncx = 376.0\ncy = 240.0",
         "fx: must be a finite number"),
        ("width = 752\nheight = 480\nfx = 470.0\nfy = 470.0\ncx = 376.0",
         "cy is missing"),
    ],
    ids=["string", "bool", "unknown", "nan", "missing"],
)
def test_a_camera_file_is_checked_like_a_config(tmp_path, body, rule):
    """Issue 39: a camera TOML took `fx = "470"`, ignored an unknown key `focal` and
    reported `width = true` as "got 1". Each is refused, exit 2, the file, key and rule
    named; a good file still gives its intrinsics."""
    import cv2

    from buoyland.field.stream import read_camera
    from buoyland.vision import Scene, render

    cam = tmp_path / "cam.toml"
    cam.write_text(body + "\n")
    img = render(0.0, 0.0, 2.0, (0.0, 0.0, 0.0), Scene(seed=0))
    cv2.imwrite(str(tmp_path / "f.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    r = CliRunner().invoke(main, ["vision", "detect", str(tmp_path / "f.png"), "--camera",
                                  str(cam)])  # fmt: skip
    assert r.exit_code == 2 and "Traceback" not in r.output, r.output
    assert str(cam) in r.output and rule in r.output
    good = tmp_path / "good.toml"
    good.write_text("width = 752\nheight = 480\nfx = 470\nfy = 470.0\ncx = 376.0\ncy = 240.0\n"
                    "distortion = [0.01, -0.002, 0, 0]\n")  # fmt: skip
    c = read_camera(good)
    assert (c.width, c.fx, c.distortion) == (752, 470.0, (0.01, -0.002, 0.0, 0.0))
