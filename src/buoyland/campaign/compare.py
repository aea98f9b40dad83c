"""Two campaigns compared statistically: means, spreads and outcome rates within their errors.

Bits differ between CPUs (a closed loop amplifies the last bit of a library function), so
regression is held statistically, not to the last bit. For each controller both campaigns
flew and each criterion both recorded:

* the means agree when ``|m_a - m_b| <= z sqrt(s_a^2 / n_a + s_b^2 / n_b)``;
* the standard deviations agree when ``|ln(s_a / s_b)| <= z sqrt(1 / (2 (n_a - 1)) +
  1 / (2 (n_b - 1)))`` (the large-sample standard error of a log standard deviation);
* each outcome's rate agrees when the two-proportion statistic with the pooled rate is at
  most ``z`` (both zero: equal).

``z = 3.5`` by default: with some 30 quantities per comparison, a true agreement raises a false
alarm with probability below 1.5 % (two-sided normal tail 4.7e-4 each). A comparison of one
campaign with itself, or with the same samples flown on another CPU, passes; a change of
physics that moves a mean by more than a few standard errors fails.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Agreement", "DEFAULT_Z", "compare_runs", "format_agreements"]

DEFAULT_Z = 3.5


@dataclass(frozen=True)
class Agreement:
    """One compared quantity: ``kind`` is ``mean``, ``std`` or ``rate``; ``score`` is the
    difference in units of its standard error (0 when both are exactly equal)."""

    controller: str
    quantity: str
    kind: str
    a: float
    b: float
    score: float
    ok: bool


def _finite(rows: Sequence[dict[str, Any]], key: str) -> np.ndarray:
    v = np.array([r.get(key, math.nan) for r in rows], dtype=float)
    v = v[np.isfinite(v)]
    return v


def _moments(
    controller: str, key: str, a: np.ndarray, b: np.ndarray, z: float
) -> list[Agreement]:
    out = []
    ma, mb = float(a.mean()), float(b.mean())
    sa, sb = float(a.std(ddof=1)), float(b.std(ddof=1))
    se = math.sqrt(sa * sa / a.size + sb * sb / b.size)
    score = 0.0 if ma == mb else (abs(ma - mb) / se if se > 0 else math.inf)
    out.append(Agreement(controller, key, "mean", ma, mb, score, score <= z))
    if sa > 0 and sb > 0:
        se_log = math.sqrt(1.0 / (2 * (a.size - 1)) + 1.0 / (2 * (b.size - 1)))
        s_score = abs(math.log(sa / sb)) / se_log
    else:
        s_score = 0.0 if sa == sb else math.inf
    out.append(Agreement(controller, key, "std", sa, sb, s_score, s_score <= z))
    return out


def _rate(controller: str, name: str, ka: int, na: int, kb: int, nb: int, z: float) -> Agreement:
    pa, pb = ka / na, kb / nb
    pooled = (ka + kb) / (na + nb)
    se = math.sqrt(pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb))
    score = 0.0 if pa == pb else (abs(pa - pb) / se if se > 0 else math.inf)
    return Agreement(controller, name, "rate", pa, pb, score, score <= z)


def compare_runs(
    a: Iterable[dict[str, Any]],
    b: Iterable[dict[str, Any]],
    criteria: Sequence[str] | None = None,
    z: float = DEFAULT_Z,
) -> list[Agreement]:
    """Compare two campaigns' runs tables, controller by controller.

    Parameters
    ----------
    a, b : iterables of dict
        Rows of two runs tables (``runs.parquet`` read with ``to_pylist()``), each with
        ``controller`` and ``outcome``.
    criteria : sequence of str, optional
        The columns whose means and standard deviations are compared (default: the thesis's
        touchdown criteria, the touchdown time and the peak tilt, and the deck-relative
        criteria where both tables have them).
    z : float
        The largest accepted difference in standard errors.

    Returns
    -------
    list of Agreement
        Every compared quantity; the campaigns agree when all are ``ok``.

    Raises
    ------
    ValueError
        When the two tables share no controller.
    """
    from .core import CRITERIA, DECK_CRITERIA

    rows_a, rows_b = list(a), list(b)
    ctrl = sorted({r["controller"] for r in rows_a} & {r["controller"] for r in rows_b})
    if not ctrl:
        raise ValueError("the two campaigns share no controller")
    if criteria is None:
        both = set(rows_a[0]) & set(rows_b[0])
        criteria = [*CRITERIA, "touchdown_time_s", "peak_tilt_deg"]
        criteria += [k for k in DECK_CRITERIA if k in both]
    out: list[Agreement] = []
    for c in ctrl:
        ra = [r for r in rows_a if r["controller"] == c]
        rb = [r for r in rows_b if r["controller"] == c]
        for key in criteria:
            va, vb = _finite(ra, key), _finite(rb, key)
            if va.size > 2 and vb.size > 2:
                out += _moments(c, key, va, vb, z)
        outcomes = sorted({r["outcome"] for r in ra} | {r["outcome"] for r in rb})
        for o in outcomes:
            ka = sum(r["outcome"] == o for r in ra)
            kb = sum(r["outcome"] == o for r in rb)
            out.append(_rate(c, f"outcome {o}", ka, len(ra), kb, len(rb), z))
    return out


def format_agreements(items: Sequence[Agreement]) -> str:
    """A Markdown table of the compared quantities, the failures marked."""
    lines = ["| controller | quantity | kind | a | b | score | agrees |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for g in items:
        lines.append(f"| {g.controller} | {g.quantity} | {g.kind} | {g.a:.5g} | {g.b:.5g} | "
                     f"{g.score:.2f} | {'yes' if g.ok else '**no**'} |")  # fmt: skip
    return "\n".join(lines)
