"""Regression without bits: a small campaign held statistically against the reference.

The reference (``data/thesis_ekf_seed0.csv.gz``, ``make_reference.py``) is 1000 Section 8-1
missions per controller with the estimators in the loop, seed 0. This test flies the first
40 of them again and requires every criterion's mean and standard deviation and every
outcome's rate to agree within 3.5 standard errors (``campaign.compare``): it passes on any
CPU, where the last bits differ, and fails when a change moves a touchdown criterion by more
than about half its spread (3.5 standard errors of a 40-run mean). The compared quantities
are real: the test also checks that a campaign with a 25 % heavier vehicle fails it.
"""

from __future__ import annotations

import csv
import gzip
from pathlib import Path

import pytest

from buoyland.campaign import CampaignSpec
from buoyland.campaign.compare import compare_runs
from buoyland.campaign.core import run_chunk
from buoyland.config import Config, to_dict

REFERENCE = Path(__file__).parent / "data" / "thesis_ekf_seed0.csv.gz"
N = 40


def _reference() -> list[dict]:
    with gzip.open(REFERENCE, "rt", newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k, v in r.items():
            if k not in ("controller", "outcome"):
                r[k] = float(v)
    return rows


def _fly(uncertainty: dict[str, float] | None = None) -> list[dict]:
    rows = []
    for ctrl in ("lin", "bks", "ibks"):
        spec = CampaignSpec(samples=N, controllers=(ctrl,), chunk_size=N, seed=0,
                            estimator="ekf", uncertainty=uncertainty or {})  # fmt: skip
        rows += run_chunk(spec.as_dict(), to_dict(Config()), ctrl, list(range(N)), 1)
    return rows


@pytest.mark.slow
def test_the_campaign_agrees_with_the_reference_within_its_errors():
    ref, now = _reference(), _fly()
    items = compare_runs(ref, now)
    assert len(items) >= 3 * 14  # 7 criteria x (mean, std) per controller, and the outcomes
    bad = [g for g in items if not g.ok]
    assert not bad, bad


@pytest.mark.slow
def test_a_heavier_vehicle_fails_the_comparison():
    """Section 8-5-1: mass x1.25 nearly doubles LIN's and BKS's sink rate at touchdown, far
    outside 3.5 standard errors; IBKS keeps its sink rate."""
    ref, heavy = _reference(), _fly({"mass": 1.25})
    bad = {(g.controller, g.quantity) for g in compare_runs(ref, heavy) if not g.ok}
    assert ("lin", "ZDTD_mps") in bad and ("bks", "ZDTD_mps") in bad
    assert ("ibks", "ZDTD_mps") not in bad
