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
