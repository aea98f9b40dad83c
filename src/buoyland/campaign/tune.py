"""Gains designed by Monte-Carlo: a multiobjective search over campaigns (Section 10-4).

The thesis placed its poles by hand and recommends instead a multiobjective optimisation over
the Monte-Carlo assessment criteria (Section 10-4, after Looye 2007). ``buoyland tune`` does
that: Optuna's NSGA-II over the controller's gains and command filters, each candidate scored
by a campaign, the candidates stored in Optuna's relational storage.

* **The search space** is declared in the schema: each field with a
  :class:`~buoyland.config.schema.Tune` (range, the controllers that read it, the fields that
  move with it), gathered by :func:`~buoyland.config.schema.tunable_fields`.
* **Constraints before flight** (:func:`margin_check`): every axis loop of the linear
  analysis (Section 9-8, with the motor lag) stable with at least :class:`MarginLimits`'s
  phase, gain and delay margins, and the velocity loops, where vision enters, with them
  beside the camera's delay. A design that breaks one is never flown; one that loses a
  vehicle in its campaign is infeasible too.
* **Objectives** (:data:`OBJECTIVES`, all minimised, :func:`objectives`) from one campaign
  of each candidate with common random numbers: every candidate flies the same sampled
  conditions and noise (the same campaign seed), so their differences are the design's.
* **Generations in step.** NSGA-II is generational; a generation's candidates are computed
  from the finished generations alone, by replaying them in order into a seeded in-memory
  NSGA-II (:func:`candidates`), never from whichever trials one worker happened to see.
  Workers (processes, or machines on one database: Optuna's way to distribute) claim the
  candidates of the current generation one at a time and wait at its end, so 1 and 2 workers
  fly the same candidates and give the same front. The first generation's first candidate is
  the design the search starts from (the thesis's gains by default): the baseline.
* **Resumable.** Each finished trial is in the database when it ends; a worker that was
  killed leaves a trial whose heartbeat stops, which the next worker marks failed after
  :data:`STALE_S` and flies again.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from ..analysis.linear import CHAINS, axis_loop, margins, velocity_loop
from ..config import Config, resolve_preset, with_overrides
from ..config.schema import Tune, tunable_fields
from .core import LOSS_KINDS, run_campaign, wilson
from .definition import CampaignSpec
from .envelope import safe_landings
from .risk import radius_at_risk

__all__ = ["OBJECTIVES", "MarginLimits", "TuneSettings", "margin_check", "objectives",
           "candidates", "work", "open_study", "front", "choose", "verify", "STALE_S"]  # fmt: skip

#: the objectives, all minimised: |mean sink - design sink| and the sink's spread (m/s), the
#: landing-area radius at a risk of 1e-6 (Fig. 8-27, m), the 99th percentile of each
#: mission's peak tilt (deg), and the upper 95 % bound of the missions that are not a safe
#: landing (:func:`~.envelope.safe_landings`)
OBJECTIVES = ("sink_error_mps", "sink_std_mps", "radius_1e-6_m", "peak_tilt_p99_deg",
              "unsafe_upper95")  # fmt: skip
#: the smallest scale of each objective when the chosen design is compared with the baseline
#: (a sink error of 2 mm/s is as good as none): m/s, m/s, m, deg, probability
SCALE_FLOOR = (0.02, 0.02, 0.02, 0.5, 0.01)
#: the objectives a design the margins refuse gets (never flown; infeasible anyway)
UNFLOWN = 1e3
#: seconds without a heartbeat after which a running trial counts as its worker's death
STALE_S = 60.0
HEARTBEAT_S = 10.0


@dataclasses.dataclass(frozen=True)
class MarginLimits:
    """The least stability margins a candidate must keep before it is flown.

    The defaults are what the thesis's gains keep, rounded down (``buoyland analysis
    margins``: axis loops with the motor lag 29.8 deg and 34 ms at 15 rad/s in roll and
    pitch; the velocity loops with the 0.1 s camera delay 28.9 deg, 9.1 dB and 0.24 s).
    The gain margin is both ways (a loop stable only above some gain has a lower margin).
    """

    phase_margin_deg: float = 25.0
    gain_margin_db: float = 6.0
    delay_margin_s: float = 0.02
    vision_delay_margin_s: float = 0.1


def margin_check(cfg: Config, limits: MarginLimits = MarginLimits()) -> dict[str, Any]:
    """The linear analysis of ``cfg``'s design against ``limits``: each loop's margins and
    ``violation``, the sum of the relative shortfalls (0: every margin met; at least 1 for a
    loop that is unstable)."""
    gm_up = 10.0 ** (limits.gain_margin_db / 20.0)
    loops: dict[str, Any] = {f"axis {c}": (axis_loop(cfg, c), limits.delay_margin_s)
                             for c in CHAINS}  # fmt: skip
    delay = _camera_delay(cfg)
    for c in ("lateral", "longitudinal"):
        loops[f"velocity {c}"] = (velocity_loop(cfg, c, delay=delay),
                                  limits.vision_delay_margin_s)  # fmt: skip
    out: dict[str, Any] = {"loops": {}}
    violation = 0.0
    for name, (loop, min_delay) in loops.items():
        m = margins(loop)
        gms = np.atleast_1d(ct.stability_margins(loop, returnall=True)[0]).astype(float)
        upper = float(gms[gms > 1].min()) if np.any(gms > 1) else math.inf
        lower = float(gms[gms < 1].max()) if np.any(gms < 1) else 0.0
        v = 0.0 if m.stable else 1.0
        v += max(0.0, 1.0 - m.phase_margin_deg / limits.phase_margin_deg)
        v += max(0.0, 1.0 - math.log(upper) / math.log(gm_up)) if upper < math.inf else 0.0
        v += max(0.0, 1.0 - math.log(1 / lower) / math.log(gm_up)) if lower > 0 else 0.0
        v += max(0.0, 1.0 - m.delay_margin_s / min_delay)
        out["loops"][name] = {"stable": m.stable, "phase_margin_deg": m.phase_margin_deg,
                              "gain_margin_upper": upper, "gain_margin_lower": lower,
                              "delay_margin_s": m.delay_margin_s, "violation": v}  # fmt: skip
        violation += v
    out["violation"] = violation
    return out


def _camera_delay(cfg: Config) -> float:
    """The camera's delay (s) the velocity loops are analysed with: the longest drawn one
    where each vehicle draws its own."""
    return float(max(cfg.sensors.camera_delay, cfg.sensors.camera_delay_max))


@dataclasses.dataclass(frozen=True)
class TuneSettings:
    """One tuning study: what it searches and how each candidate is scored.

    ``population`` candidates a generation, ``generations`` of them; each candidate flies
    ``samples`` missions of ``world`` (``sea_state``) with the estimator ``estimator`` on
    campaign seed ``seed``, the same for every candidate."""

    controller: str = "ibks"
    world: str = "thesis"
    sea_state: int = 4
    samples: int = 100
    seed: int = 1
    population: int = 20
    generations: int = 5
    estimator: str = "ekf"
    limits: MarginLimits = MarginLimits()

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def trials(self) -> int:
        return self.population * self.generations

    def spec(self, samples: int | None = None, seed: int | None = None) -> CampaignSpec:
        return CampaignSpec(samples=samples or self.samples, controllers=(self.controller,),
                            estimator=self.estimator, seed=self.seed if seed is None else seed,
                            sea_state=self.sea_state, world=self.world)  # fmt: skip


def search_space(controller: str) -> dict[str, Tune]:
    """The fields searched for ``controller`` (the schema's declarations)."""
    return tunable_fields(controller)


def distributions(controller: str) -> dict[str, Any]:
    """Optuna's distribution of each searched field (log-uniform over its range)."""
    from optuna.distributions import FloatDistribution

    return {k: FloatDistribution(t.low, t.high, log=True)
            for k, t in search_space(controller).items()}  # fmt: skip


def candidate_config(base: Config, params: dict[str, float], controller: str) -> Config:
    """``base`` with a candidate's ``params`` (and the fields that move with each)."""
    overrides: dict[str, float] = {}
    space = search_space(controller)
    for path, value in params.items():
        overrides[path] = float(value)
        section = path.rsplit(".", 1)[0]
        for other in space[path].moves_with:
            overrides[f"{section}.{other}"] = float(value)
    return with_overrides(base, overrides)


def base_params(base: Config, controller: str) -> dict[str, float]:
    """The searched fields' values in ``base`` (the baseline candidate); a value outside
    its range is refused, naming the field."""
    from ..config import ConfigError

    out = {}
    for path, t in search_space(controller).items():
        obj: Any = base
        for part in path.split("."):
            section, obj = obj, getattr(obj, part)
        if float(obj) == 0.0 and t.zero_means:  # "0 = as that field": start from it
            obj = getattr(section, t.zero_means)
        if not t.low <= float(obj) <= t.high:
            raise ConfigError(path, f"the tuner searches {t.low:g}..{t.high:g}; the config's "
                                    f"{float(obj):g} is outside it")  # fmt: skip
        out[path] = float(obj)
    return out


def objectives(runs: Any, target_sink: float, world: str) -> tuple[list[float], dict[str, Any]]:
    """The :data:`OBJECTIVES` of one candidate's runs table (pandas) and what else a reader
    wants of it (lost vehicles, unsafe landings, missions)."""
    n = len(runs)
    col = "ZDTD_rel_mps" if world == "sea" else "ZDTD_mps"
    sink = runs[col].to_numpy(float)
    sink = sink[np.isfinite(sink)]
    lost = int(runs["status"].astype(str).isin(list(LOSS_KINDS)).sum())
    unsafe = n - int(safe_landings(runs).sum())
    tilt = runs["peak_tilt_deg"].to_numpy(float)
    tilt = tilt[np.isfinite(tilt)]
    landed = np.isfinite(runs["XTD_m"].to_numpy(float))
    fits = [(float(x.mean()), float(x.std(ddof=1)))
            for x in (runs[k].to_numpy(float)[landed] for k in ("XTD_m", "YTD_m"))
            if x.size >= 2]  # fmt: skip
    values = [
        abs(float(sink.mean()) - target_sink) if sink.size else UNFLOWN,
        float(sink.std(ddof=1)) if sink.size >= 2 else UNFLOWN,
        _radius(fits),
        float(np.percentile(tilt, 99)) if tilt.size else UNFLOWN,
        wilson(unsafe, n)[1],
    ]
    return values, {"missions": n, "lost": lost, "unsafe": unsafe}


def _radius(fits: list[tuple[float, float]]) -> float:
    """The landing-area radius at 1e-6 of the fits; where an axis has no spread (a few
    identical touchdowns, as a bootstrap can draw) that axis's offset itself."""
    if not fits:
        return UNFLOWN
    if all(sd > 0 for _, sd in fits):
        return radius_at_risk(fits, 1e-6)
    return max(abs(mu) if sd == 0 else radius_at_risk([(mu, sd)], 1e-6) for mu, sd in fits)


def evaluate(settings: TuneSettings, base: Config, params: dict[str, float],
             folder: Path) -> dict[str, Any]:  # fmt: skip
    """Score one candidate: its margins first (a design that breaks one is not flown), then
    its campaign into ``folder``. Returns values, constraints and the figures behind them."""
    cfg = candidate_config(base, params, settings.controller)
    flown = resolve_preset(cfg, settings.world)  # what the campaign flies, presets applied
    check = margin_check(flown, settings.limits)
    record: dict[str, Any] = {"margins": check["violation"],
                              "loops": {k: v["violation"] for k, v in check["loops"].items()}}
    if check["violation"] > 0:
        return {**record, "flown": False, "values": [UNFLOWN] * len(OBJECTIVES),
                "constraints": {"margins": check["violation"], "lost": 0.0}}  # fmt: skip
    runs = run_campaign(settings.spec(), folder, cfg, workers=1,
                        resume=(folder / "campaign.json").exists()).to_pandas()  # fmt: skip
    values, info = objectives(runs, flown.mission.sink_rate, settings.world)
    return {**record, **info, "flown": True, "values": values,
            "constraints": {"margins": 0.0, "lost": float(info["lost"])}}  # fmt: skip


# ----------------------------------------------------------------------------- the study


def _quiet_optuna() -> Any:
    import warnings

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def open_study(storage: str, name: str, settings: TuneSettings, base: Config,
               resume: bool) -> Any:  # fmt: skip
    """Create the study ``name`` in ``storage`` (an Optuna RDB URL), or with ``resume`` load
    it; a study that exists is never overwritten, and one made with other settings (or
    another baseline) is refused with the difference named."""
    optuna = _quiet_optuna()
    from ..config import ConfigError

    rdb = optuna.storages.RDBStorage(storage, engine_kwargs=_engine_kwargs(storage))
    names = [s.study_name for s in optuna.get_all_study_summaries(rdb)]
    mine = {"settings": settings.as_dict(), "baseline": base_params(base, settings.controller),
            "space": {k: [t.low, t.high, list(t.moves_with)]
                      for k, t in search_space(settings.controller).items()}}  # fmt: skip
    if name in names:
        if not resume:
            raise ConfigError("--storage", f"study {name!r} exists in {storage}; give --resume "
                                           "to go on with it (or another --study)")  # fmt: skip
        study = optuna.load_study(study_name=name, storage=rdb)
        there = json.loads(study.user_attrs.get("buoyland", "{}"))
        if there != json.loads(json.dumps(mine)):
            diff = [k for k in mine if json.dumps(there.get(k), sort_keys=True)
                    != json.dumps(mine[k], sort_keys=True)]  # fmt: skip
            raise ConfigError("--resume", f"study {name!r} was made with other {', '.join(diff)}"
                                          f"; give the same options, or another --study")
        return study
    study = optuna.create_study(study_name=name, storage=rdb, load_if_exists=True,
                                directions=["minimize"] * len(OBJECTIVES),
                                sampler=optuna.samplers.RandomSampler(seed=0))  # fmt: skip
    study.set_user_attr("buoyland", json.dumps(mine))
    study.set_metric_names(list(OBJECTIVES))
    return study


def _engine_kwargs(storage: str) -> dict[str, Any]:
    """SQLite waits for a writer instead of failing when several workers share the file."""
    return {"connect_args": {"timeout": 120}} if storage.startswith("sqlite") else {}


def _finished(trials: list[Any], settings: TuneSettings) -> dict[tuple[int, int], Any]:
    """(generation, slot) -> its finished trial (the first to finish, where two did)."""
    out: dict[tuple[int, int], Any] = {}
    for t in sorted(trials, key=lambda t: t.number):
        if t.state.name == "COMPLETE" and "slot" in t.user_attrs:
            out.setdefault((t.user_attrs["generation"], t.user_attrs["slot"]), t)
    return out


def candidates(settings: TuneSettings, baseline: dict[str, float],
               finished: dict[tuple[int, int], Any], generation: int) -> list[dict[str, float]]:
    """The candidates of ``generation``: the finished generations replayed in order into a
    seeded in-memory NSGA-II (Optuna's), which then proposes the next. They depend only on
    the seed and the finished results, never on how many workers flew them."""
    optuna = _quiet_optuna()
    space = distributions(settings.controller)
    sampler = optuna.samplers.NSGAIISampler(population_size=settings.population,
                                            seed=settings.seed)  # fmt: skip
    study = optuna.create_study(directions=["minimize"] * len(OBJECTIVES), sampler=sampler)
    study.enqueue_trial(baseline)
    for g in range(generation + 1):
        trials = [study.ask(space) for _ in range(settings.population)]
        if g == generation:
            return [dict(t.params) for t in trials]
        for slot, t in enumerate(trials):
            done = finished[(g, slot)]
            for key, value in json.loads(done.user_attrs["constraints"]).items():
                t.set_constraint(key, value)
            study.tell(t, done.values)
    raise AssertionError("unreachable")


def _claim(study: Any, params: dict[str, float], space: dict[str, Any], generation: int,
           slot: int) -> Any:  # fmt: skip
    """A new running trial of ``params`` marked with its generation and slot, written in one
    step (the storage numbers it), so that a worker that looks next sees whose it is.
    (Enqueued trials are not used: SQLite takes no row locks, and two workers could pop the
    same waiting trial.)"""
    import optuna
    from optuna.trial import TrialState

    storage = study._storage
    template = optuna.trial.create_trial(
        state=TrialState.RUNNING, params=params, distributions=space,
        user_attrs={"generation": generation, "slot": slot, "heartbeat": time.time()})
    trial_id = storage.create_new_trial(storage.get_study_id_from_name(study.study_name),
                                        template_trial=template)  # fmt: skip
    return optuna.trial.Trial(study, trial_id)


def _heartbeat(study: Any, trial: Any, stop: threading.Event) -> None:
    while not stop.wait(HEARTBEAT_S):
        study._storage.set_trial_user_attr(trial._trial_id, "heartbeat", time.time())


def _fail_stale(study: Any, now: float) -> None:
    """Mark failed the running trials whose worker stopped beating (killed)."""
    from optuna.trial import TrialState

    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        beat = t.user_attrs.get("heartbeat", t.datetime_start.timestamp()
                                if t.datetime_start else now)  # fmt: skip
        if now - beat > STALE_S:
            try:
                study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
            except RuntimeError:  # it finished (or was failed by another worker) meanwhile
                pass


def work(study: Any, settings: TuneSettings, base: Config, out: Path,
         progress: Callable[[str], None] | None = None, poll_s: float = 2.0,
         evaluator: Callable[..., dict[str, Any]] = evaluate) -> int:  # fmt: skip
    """One worker: claim the current generation's candidates one at a time, fly each, store
    it, and wait at the end of each generation for the others' trials, until every
    generation is finished. Returns the number of trials this worker flew."""
    from optuna.trial import TrialState

    baseline = base_params(base, settings.controller)
    space = distributions(settings.controller)
    cache: dict[int, list[dict[str, float]]] = {}
    flown = 0
    while True:
        _fail_stale(study, time.time())
        trials = study.get_trials(deepcopy=False)
        finished = _finished(trials, settings)
        generation = next((g for g in range(settings.generations)
                           if any((g, s) not in finished for s in range(settings.population))),
                          None)  # fmt: skip
        if generation is None:
            return flown
        if generation not in cache:
            cache[generation] = candidates(settings, baseline, finished, generation)
        busy = {(t.user_attrs.get("generation"), t.user_attrs.get("slot")) for t in trials
                if t.state == TrialState.RUNNING}  # fmt: skip
        free = [s for s in range(settings.population)
                if (generation, s) not in finished and (generation, s) not in busy]
        if not free:
            time.sleep(poll_s)  # the generation's last trials are another worker's
            continue
        slot = free[0]
        trial = _claim(study, cache[generation][slot], space, generation, slot)
        key = (generation, slot)
        claims = [t.number for t in study.get_trials(deepcopy=False)
                  if (t.user_attrs.get("generation"), t.user_attrs.get("slot")) == key
                  and t.state in (TrialState.RUNNING, TrialState.COMPLETE)]  # fmt: skip
        if min(claims) != trial.number:
            study.tell(trial, state=TrialState.FAIL)  # another worker has that candidate
            continue
        stop = threading.Event()
        beat = threading.Thread(target=_heartbeat, args=(study, trial, stop), daemon=True)
        beat.start()
        started = time.perf_counter()
        try:
            result = evaluator(settings, base, dict(trial.params),
                               out / "trials" / f"{trial.number:05d}")  # fmt: skip
        except BaseException:
            stop.set()
            study.tell(trial, state=TrialState.FAIL)
            raise
        stop.set()
        beat.join()
        for k, v in result.items():
            if k not in ("values", "constraints"):
                trial.set_user_attr(k, v)
        trial.set_user_attr("constraints", json.dumps(result["constraints"]))
        trial.set_user_attr("wall_s", time.perf_counter() - started)
        for k, v in result["constraints"].items():
            trial.set_constraint(k, v)
        study.tell(trial, result["values"])
        flown += 1
        if progress is not None:
            done = len(_finished(study.get_trials(deepcopy=False), settings))
            progress(_trial_line(trial.number, key, done, settings, result,
                                 time.perf_counter() - started))  # fmt: skip


def _trial_line(number: int, key: tuple[int, int], done: int, settings: TuneSettings,
                result: dict[str, Any], wall: float) -> str:  # fmt: skip
    head = (f"trial {done}/{settings.trials} (#{number}, generation {key[0]}, "
            f"candidate {key[1]})")  # fmt: skip
    if not result["flown"]:
        return f"{head}: margins short ({result['margins']:.2f}), not flown"
    v = result["values"]
    return (f"{head}: sink error {v[0]:.3f} m/s, spread {v[1]:.3f} m/s, radius {v[2]:.3f} m, "
            f"peak tilt p99 {v[3]:.1f} deg, unsafe <= {v[4]:.3f}, lost {result['lost']} "
            f"[{wall:.1f} s]")  # fmt: skip


# ----------------------------------------------------------------------------- results


def records(study: Any, settings: TuneSettings) -> list[dict[str, Any]]:
    """Every finished candidate: generation, slot, params, objectives, feasibility."""
    rows = []
    for (g, s), t in sorted(_finished(study.get_trials(deepcopy=False), settings).items()):
        cons = json.loads(t.user_attrs["constraints"])
        rows.append({"trial": t.number, "generation": g, "slot": s, "params": dict(t.params),
                     "values": dict(zip(OBJECTIVES, t.values, strict=True)),
                     "feasible": all(v <= 0 for v in cons.values()), "constraints": cons,
                     "baseline": (g, s) == (0, 0)})  # fmt: skip
    return rows


def front(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The feasible candidates no other feasible one dominates (the Pareto front)."""
    ok = [r for r in rows if r["feasible"]]
    v = np.array([[r["values"][k] for k in OBJECTIVES] for r in ok]).reshape(len(ok), -1)
    keep = []
    for i in range(len(ok)):
        dominated = np.any(np.all(v <= v[i], axis=1) & np.any(v < v[i], axis=1))
        if not dominated:
            keep.append(ok[i])
    return keep


def choose(front_rows: list[dict[str, Any]], baseline: dict[str, Any]) -> dict[str, Any]:
    """The design of the front, other than the baseline, whose worst change from the
    baseline (each objective's change scaled by the larger of the baseline's value and
    :data:`SCALE_FLOOR`) is least, ties to the larger mean gain: the most even improvement
    on the baseline, never a large loss on one criterion for gains on the others. The
    baseline itself where the front holds nothing else."""
    scale = np.maximum([baseline["values"][k] for k in OBJECTIVES], SCALE_FLOOR)
    base = np.array([baseline["values"][k] for k in OBJECTIVES])

    def rank(r: dict[str, Any]) -> tuple[float, float, int]:
        change = (np.array([r["values"][k] for k in OBJECTIVES]) - base) / scale
        return float(np.max(change)), float(np.mean(change)), r["trial"]

    others = [r for r in front_rows if not r["baseline"]]
    return min(others, key=rank) if others else baseline


def tuned_toml(params: dict[str, float], settings: TuneSettings, note: str = "") -> str:
    """The chosen design as a config file ``simulate`` and ``montecarlo`` take: only the
    tuned fields (and those that move with them); the rest stays the world's."""
    import tomli_w

    data: dict[str, Any] = {}
    space = search_space(settings.controller)
    for path, value in params.items():
        section, name = path.rsplit(".", 1)
        node = data
        for part in section.split("."):
            node = node.setdefault(part, {})
        node[name] = float(value)
        for other in space[path].moves_with:
            node[other] = float(value)
    head = (f"# buoyland tune: the chosen {settings.controller.upper()} design, "
            f"{settings.world} world" + (f", Beaufort {settings.sea_state}"
                                         if settings.world == "sea" else "") + "\n")  # fmt: skip
    return head + "".join(f"# {line}\n" for line in note.splitlines() if line) + \
        tomli_w.dumps(data)


def front_figure(rows: list[dict[str, Any]], front_rows: list[dict[str, Any]],
                 chosen: dict[str, Any], baseline: dict[str, Any], path: Any,
                 title: str) -> None:  # fmt: skip
    """The front at a glance: every objective of each front design relative to the
    baseline (1 = the baseline; under 1 better), the chosen design drawn out; and the
    trade-off between the landing-area radius and the sink spread of every feasible
    candidate, the front marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = ["sink error", "sink spread", "radius at 1e-6", "peak tilt p99", "unsafe bound"]
    base = np.array([baseline["values"][k] for k in OBJECTIVES])
    scale = np.maximum(base, SCALE_FLOOR)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.4),
                                 gridspec_kw={"width_ratios": [3, 2]})  # fmt: skip
    x = np.arange(len(OBJECTIVES))
    for r in front_rows:
        v = (np.array([r["values"][k] for k in OBJECTIVES]) - base) / scale + 1.0
        ax.plot(x, v, color="0.6", lw=0.8, alpha=0.7)
    v = (np.array([chosen["values"][k] for k in OBJECTIVES]) - base) / scale + 1.0
    ax.plot(x, v, "o-", color="C3", lw=2, label=f"chosen (trial {chosen['trial']})")
    ax.plot(x, np.ones_like(x, dtype=float), "s--", color="k", lw=1.2, label="baseline")
    ax.plot([], [], color="0.6", label=f"front ({len(front_rows)} designs)")
    ax.set_xticks(x, labels, rotation=15)
    ax.set_ylabel("relative to the baseline (1 = baseline, lower is better)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    feas = [r for r in rows if r["feasible"]]
    bx.scatter([r["values"]["sink_std_mps"] for r in feas],
               [r["values"]["radius_1e-6_m"] for r in feas], s=12, color="0.75",
               label="feasible candidates")  # fmt: skip
    bx.scatter([r["values"]["sink_std_mps"] for r in front_rows],
               [r["values"]["radius_1e-6_m"] for r in front_rows], s=18, color="C0",
               label="front")  # fmt: skip
    bx.scatter([baseline["values"]["sink_std_mps"]], [baseline["values"]["radius_1e-6_m"]],
               marker="s", color="k", s=40, label="baseline")  # fmt: skip
    bx.scatter([chosen["values"]["sink_std_mps"]], [chosen["values"]["radius_1e-6_m"]],
               marker="o", color="C3", s=50, label="chosen")  # fmt: skip
    bx.set_xlabel("sink-rate spread at touchdown (m/s)")
    bx.set_ylabel("landing-area radius at 1e-6 (m)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------- verification

def _criteria(target: float, world: str) -> dict[str, Callable[[Any], float]]:
    """The verification's criteria: each maps a campaign's runs (pandas) to one number, lower
    better (the objectives, with the observed unsafe rate in place of its bound)."""
    def values(runs: Any) -> list[float]:
        return objectives(runs, target, world)[0]

    def unsafe(runs: Any) -> float:
        return float(1.0 - safe_landings(runs).mean())

    return {"sink_error_mps": lambda r: values(r)[0], "sink_std_mps": lambda r: values(r)[1],
            "radius_1e-6_m": lambda r: values(r)[2],
            "peak_tilt_p99_deg": lambda r: values(r)[3], "unsafe_rate": unsafe}  # fmt: skip


def compare_paired(base_runs: Any, tuned_runs: Any, target: float, world: str,
                   resamples: int = 2000, seed: int = 0) -> list[dict[str, Any]]:
    """Each criterion of the baseline and the tuned design on the same held-out missions,
    and the 95 % interval of their difference (tuned - baseline) by a paired bootstrap over
    the missions (common random numbers: mission i of both flew the same conditions).
    ``verdict``: better or worse where the interval excludes 0, else same."""
    base_runs = base_runs.sort_values("sample").reset_index(drop=True)
    tuned_runs = tuned_runs.sort_values("sample").reset_index(drop=True)
    if not np.array_equal(base_runs["sample"], tuned_runs["sample"]):
        raise ValueError("the two campaigns did not fly the same samples")
    rng = np.random.default_rng(seed)
    n = len(base_runs)
    rows = []
    for name, f in _criteria(target, world).items():
        a, b = f(base_runs), f(tuned_runs)
        diffs = np.empty(resamples)
        for i in range(resamples):
            idx = rng.integers(0, n, n)
            diffs[i] = f(tuned_runs.iloc[idx]) - f(base_runs.iloc[idx])
        lo, hi = (float(v) for v in np.percentile(diffs, [2.5, 97.5]))
        verdict = "better" if hi < 0 else "worse" if lo > 0 else "same"
        rows.append({"criterion": name, "baseline": a, "tuned": b, "difference": b - a,
                     "ci95": [lo, hi], "verdict": verdict})  # fmt: skip
    return rows


def verify(settings: TuneSettings, base: Config, params: dict[str, float], samples: int,
           seed: int, out: Path, workers: int = 1, progress: Any = None,
           resume: bool = True, name: str = "tuned") -> dict[str, Any]:  # fmt: skip
    """Fly the baseline and the tuned design on ``samples`` missions of campaign seed
    ``seed`` (one the search never saw) into ``out/baseline`` and ``out/NAME`` (a name of
    the design's own, so that a study that grew and chose another design never resumes an
    earlier one's campaign), and compare them (:func:`compare_paired`), with the tuned
    design's margins."""
    if seed == settings.seed:
        raise ValueError(f"--verify-seed: must differ from the tuning seed {settings.seed} "
                         "(a held-out campaign)")  # fmt: skip
    spec = settings.spec(samples=samples, seed=seed)
    tuned_cfg = candidate_config(base, params, settings.controller)
    runs = {}
    for i, (role, folder, cfg) in enumerate((("baseline", out / "baseline", base),
                                             ("tuned", out / name, tuned_cfg))):  # fmt: skip

        def report(done: int, _all: int, before: int = i * samples) -> None:
            if progress is not None:
                progress(before + done, 2 * samples)

        keep = resume and (folder / "campaign.json").exists()
        runs[role] = run_campaign(spec, folder, cfg, workers=workers, resume=keep,
                                  progress=report).to_pandas()  # fmt: skip
    target = resolve_preset(base, settings.world).mission.sink_rate
    rows = compare_paired(runs["baseline"], runs["tuned"], target, settings.world)
    lost = {k: int(v["status"].astype(str).isin(list(LOSS_KINDS)).sum()) for k, v in runs.items()}
    check = margin_check(resolve_preset(tuned_cfg, settings.world), settings.limits)
    return {"samples": samples, "seed": seed, "rows": rows, "lost": lost,
            "margins_met": check["violation"] == 0, "margins": check["loops"]}  # fmt: skip
