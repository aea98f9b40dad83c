"""The tuner: margins before flight, generations in step, resume, and a tiny real run."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("optuna")

from buoyland.campaign import tune as T  # noqa: E402
from buoyland.cli import main  # noqa: E402
from buoyland.config import Config, load_config  # noqa: E402


def test_the_thesis_design_keeps_the_stated_margins() -> None:
    """The default limits are met by the thesis's gains (Table E-1): its roll axis loop has
    29.8 deg of phase margin and 34 ms of delay margin with the motor lag (the limits: 25 deg,
    20 ms), its velocity loops 28.9 deg, 9.1 dB and 0.24 s beside the 0.1 s camera delay
    (the limits: 25 deg, 6 dB, 0.1 s)."""
    check = T.margin_check(Config())
    assert check["violation"] == 0.0
    lat = check["loops"]["axis lateral"]
    assert lat["phase_margin_deg"] == pytest.approx(29.8, abs=0.1)
    assert lat["delay_margin_s"] == pytest.approx(0.034, abs=0.001)
    vel = check["loops"]["velocity lateral"]
    assert 20 * np.log10(vel["gain_margin_upper"]) == pytest.approx(9.1, abs=0.1)


def test_the_constraint_rejects_an_unstable_design_before_flying_it(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:  # fmt: skip
    """A roll-rate loop as slow as its attitude loop (tau_p = tau_phi = 0.1 s) leaves the
    cascade without separation: the linear analysis finds the axis loop short of its
    margins, and the candidate is scored without a campaign (run_campaign is never called)."""
    def no_flight(*a: Any, **k: Any) -> None:
        raise AssertionError("a design short of its margins was flown")

    monkeypatch.setattr(T, "run_campaign", no_flight)
    params = {**T.base_params(Config(), "ibks"), "controller.gains.tau_p": 0.1,
              "controller.gains.tau_phi": 0.1}  # fmt: skip
    result = T.evaluate(T.TuneSettings(samples=4), Config(), params, tmp_path / "t")
    assert result["flown"] is False
    assert result["constraints"]["margins"] > 0
    assert result["loops"]["axis lateral"] > 0
    # the unstable extreme: the loop has no stable closed loop at all
    check = T.margin_check(T.candidate_config(Config(), params, "ibks"))
    assert check["loops"]["axis lateral"]["violation"] > 0


def _fake(settings: T.TuneSettings, base: Config, params: dict[str, float],
          folder: Path) -> dict[str, Any]:  # fmt: skip
    """A cheap, deterministic stand-in for a campaign: five objectives of the parameters
    (two of them in conflict), one constraint."""
    x = np.log(np.array(list(params.values())))
    time.sleep(0.01)
    values = [float((x[0] + 3) ** 2), float((x[0] + 2.5) ** 2 + x[1] ** 2), float(abs(x[2])),
              float(x[3] ** 2), float(abs(x[4] - x[5]))]  # fmt: skip
    cons = {"margins": max(0.0, float(x[1] + 1.0)), "lost": 0.0}
    return {"flown": True, "values": values, "constraints": cons, "lost": 0, "margins": 0.0}


def _study(tmp_path: Path, name: str, settings: T.TuneSettings) -> Any:
    url = f"sqlite:///{tmp_path / 'tune.db'}"
    return T.open_study(url, name, settings, Config(), resume=False), url


def _front(study: Any, settings: T.TuneSettings) -> list[tuple[Any, ...]]:
    rows = T.records(study, settings)
    return sorted((r["generation"], r["slot"], tuple(r["params"].values()),
                   tuple(r["values"].values())) for r in T.front(rows))  # fmt: skip


def test_one_and_two_workers_give_the_same_front(tmp_path: Path) -> None:
    """Four generations of six: two workers on one storage (threads here, processes or
    machines in use) claim candidates one at a time and wait at each generation's end, so
    they fly exactly the candidates one worker flies, and the fronts are equal to the bit;
    no candidate is flown twice."""
    import optuna

    settings = T.TuneSettings(population=6, generations=4, seed=3)
    one, _ = _study(tmp_path, "one", settings)
    assert T.work(one, settings, Config(), tmp_path, poll_s=0.05, evaluator=_fake) == 24
    two, url = _study(tmp_path, "two", settings)
    counts: list[int] = []

    def worker() -> None:
        s = optuna.load_study(study_name="two", storage=url)
        counts.append(T.work(s, settings, Config(), tmp_path, poll_s=0.05, evaluator=_fake))

    threads = [threading.Thread(target=worker) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sum(counts) == 24
    assert _front(one, settings) == _front(two, settings)
    assert len(T.records(two, settings)) == 24
    base = next(r for r in T.records(one, settings) if r["baseline"])
    assert base["params"] == T.base_params(Config(), "ibks")


def test_a_killed_worker_loses_no_finished_trial(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """A worker stopped after five trials, and one killed in its sixth: the kill leaves that
    trial running with a stopped heartbeat. The next worker marks it failed once its beat is
    older than STALE_S and flies that candidate again; the five finished trials are kept,
    not flown again, and the front is the one of a run never stopped."""
    from optuna.trial import TrialState

    settings = T.TuneSettings(population=4, generations=3, seed=5)
    clean, _ = _study(tmp_path, "clean", settings)
    T.work(clean, settings, Config(), tmp_path, poll_s=0.05, evaluator=_fake)

    killed, _ = _study(tmp_path, "killed", settings)
    flown: list[dict[str, float]] = []

    class Stop(Exception):
        pass

    def stops_at_the_sixth(*a: Any) -> dict[str, Any]:
        if len(flown) == 5:
            raise Stop
        flown.append(a[2])
        return _fake(*a)

    with pytest.raises(Stop):
        T.work(killed, settings, Config(), tmp_path, poll_s=0.05, evaluator=stops_at_the_sixth)
    # what a kill -9 in the next trial leaves: its claim, running, the heartbeat stopped
    finished = T._finished(killed.get_trials(), settings)
    nxt = T.candidates(settings, T.base_params(Config(), "ibks"), finished, 1)[1]
    killed.enqueue_trial(nxt, user_attrs={"generation": 1, "slot": 1})
    orphan = killed.ask(T.distributions("ibks"))
    orphan.set_user_attr("heartbeat", time.time() - 10.0)
    states = [t.state for t in killed.get_trials()]
    assert states.count(TrialState.COMPLETE) == 5 and states.count(TrialState.RUNNING) == 1
    kept = {t.number: t.values for t in killed.get_trials() if t.state == TrialState.COMPLETE}
    monkeypatch.setattr(T, "STALE_S", 5.0)
    again: list[dict[str, float]] = []

    def counting(*a: Any) -> dict[str, Any]:
        again.append(a[2])
        return _fake(*a)

    assert T.work(killed, settings, Config(), tmp_path, poll_s=0.05, evaluator=counting) == 7
    after = {t.number: t.values for t in killed.get_trials() if t.state == TrialState.COMPLETE}
    assert all(after[n] == v for n, v in kept.items())  # the finished five were kept
    assert len(flown) + len(again) == settings.trials  # and none of them flown again
    assert killed.get_trials()[orphan.number].state == TrialState.FAIL
    assert _front(clean, settings) == _front(killed, settings)


def test_a_tiny_tuning_run_writes_a_front_and_a_config_simulate_takes(tmp_path: Path) -> None:
    """Two generations of two IBKS candidates of three missions each, and a verification of
    four: the front (JSON, CSV, figure), tuned.toml with the tuned gains, which `simulate`
    flies, and verify.json; a second run on the same storage without --resume is refused
    (exit 2), with it the study is complete and nothing is flown again."""
    out = tmp_path / "tune"
    args = ["tune", "--trials", "4", "--population", "2", "--samples", "3",
            "--verify-samples", "4", "--out", str(out)]  # fmt: skip
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    for name in ("front.json", "front.csv", "front.png", "tuned.toml", "verify.json"):
        assert (out / name).stat().st_size > 0, name
    doc = json.loads((out / "front.json").read_text())
    assert len(doc["candidates"]) == 4 and doc["front"]
    tuned = load_config(out / "tuned.toml")
    chosen = doc["chosen"]["params"]
    assert tuned.controller.gains.tau_p == pytest.approx(chosen["controller.gains.tau_p"])
    assert tuned.controller.gains.tau_q == tuned.controller.gains.tau_p  # moves with it
    sim = CliRunner().invoke(main, ["simulate", "--controller", "ibks", "--config",
                                    str(out / "tuned.toml"), "--out", str(tmp_path / "sim")])
    assert sim.exit_code == 0, sim.output
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 2 and "--resume" in again.output
    resumed = CliRunner().invoke(main, [*args, "--resume", "--verify-samples", "0"])
    assert resumed.exit_code == 0, resumed.output
    assert "/4 (#" not in resumed.output  # the study was complete: nothing flown again


def test_a_storage_that_does_not_open_is_refused_and_nothing_is_written(tmp_path: Path) -> None:
    """A storage URL SQLAlchemy cannot open, a verification seed equal to the search's, and
    a config whose gain lies outside its declared range: each exit 2 with the option or field
    named, before any flight, and leave no output folder."""
    out = tmp_path / "t"
    r = CliRunner().invoke(main, ["tune", "--storage", "nonsense://x", "--out", str(out)])
    assert r.exit_code == 2 and "--storage" in r.output and not out.exists()
    r = CliRunner().invoke(main, ["tune", "--verify-seed", "1", "--out", str(out)])
    assert r.exit_code == 2 and "--verify-seed" in r.output and not out.exists()
    cfg = tmp_path / "fast.toml"
    cfg.write_text("[controller.gains]\ntau_p = 0.01\n")
    r = CliRunner().invoke(main, ["tune", "--config", str(cfg), "--out", str(out)])
    assert r.exit_code == 2 and "controller.gains.tau_p" in r.output and not out.exists()
