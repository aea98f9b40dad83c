"""The operability envelope: what counts as a safe landing, the limit, and a small chart."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from buoyland.campaign.envelope import envelope_table, operable_limit, safe_landings
from buoyland.cli import main


def _runs(rows: list[tuple[str, float, float]], controller: str = "ibks") -> pd.DataFrame:
    return pd.DataFrame({
        "controller": controller, "outcome": [r[0] for r in rows],
        "ZDTD_rel_mps": [r[1] for r in rows], "tilt_from_deck_deg": [r[2] for r in rows],
        "lull_hold_s": [10.0] * len(rows),
    })  # fmt: skip


def test_a_safe_landing_keeps_every_limit() -> None:
    """Landed, relative sink under 1.0 m/s, tilt from the deck's normal under 10 deg: only
    the first row; the others break one limit each (or tipped over / were lost)."""
    t = _runs([("landed", 0.5, 3.0), ("landed", 1.05, 3.0), ("landed", 0.5, 10.5),
               ("tipped over", 0.5, 3.0), ("lost", math.nan, math.nan)])  # fmt: skip
    assert safe_landings(t).tolist() == [True, False, False, False, False]


def test_the_limit_is_where_the_probability_first_falls_short() -> None:
    """200 of 200 safe at levels 0-3, 197 at 4 (98.5 %), 200 at 5: the estimate stays at or
    above 99 % up to 3 (a level past a shortfall does not count), and the Wilson interval's
    lower bound (98.1 % for 200 of 200) never reaches it."""
    good = [("landed", 0.5, 2.0)] * 200
    camps = {lv: _runs(good) for lv in (0, 1, 2, 3, 5)}
    camps[4] = _runs([("landed", 0.5, 2.0)] * 197 + [("landed", 1.2, 2.0)] * 3)
    rows = envelope_table(camps)
    assert [r["safe"] for r in rows] == [200, 200, 200, 200, 197, 200]
    assert rows[0]["p_safe_ci95"][0] == pytest.approx(0.9812, abs=1e-4)
    assert operable_limit(rows, "ibks") == 3
    assert operable_limit(rows, "ibks", key="lower") is None
    assert rows[0]["mean_wait_s"] == 10.0


def test_a_small_envelope_flies_and_charts(tmp_path: Path) -> None:
    """Two levels x 2 missions with IBKS: exit 0, the chart, the JSON (one row per level, a
    probability inside its interval) and the report; each level an ordinary campaign."""
    out = tmp_path / "env"
    r = CliRunner().invoke(main, ["envelope", "--samples", "2", "--controllers", "ibks",
                                  "--levels", "1,4", "--workers", "1", "--out", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "envelope.json").read_text())
    assert [row["beaufort"] for row in doc["rows"]] == [1, 4]
    for row in doc["rows"]:
        lo, hi = row["p_safe_ci95"]
        assert row["missions"] == 2 and lo <= row["p_safe"] <= hi
    assert (out / "envelope.png").stat().st_size > 10_000
    assert "Operability envelope" in (out / "report.html").read_text()
    assert (out / "beaufort-4" / "runs.parquet").exists()


def test_bad_levels_are_refused(tmp_path: Path) -> None:
    r = CliRunner().invoke(main, ["envelope", "--levels", "3-9", "--out", str(tmp_path / "e")])
    assert r.exit_code == 2 and "Beaufort levels are 0..6" in r.output
    assert not (tmp_path / "e").exists()
