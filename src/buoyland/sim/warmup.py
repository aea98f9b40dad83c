"""Compile the numba kernels of a run in parallel processes before it starts (a cold cache).

numba compiles each kernel at its first call, one after the other: about a minute on two
cores for the mission (``docs/design.md``, "Cold start"). The kernels do not depend on each
other's machine code, and numba's on-disk cache is shared by processes, so
:func:`compile_kernels` hands them out to worker processes by group and the run then loads
them from the cache.

How a worker compiles only its group: it flies the run for a few control steps (the same
construction and the same calls as the run itself, so the same argument types and the same
cache entries), with every out-parameter kernel (annotated ``-> None``) of the other groups
skipped at its first call from Python. A skipped kernel writes nothing, so the flight goes
on with zeros where its outputs would be; kernels that return a value (the set-up ones, a
fraction of a second) compile wherever they are called. The heave filters run only in the
observation, so their group feeds each filter of the run a synthetic sea instead.

A worker that fails costs only time: what it did not compile, the run compiles.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

__all__ = ["GROUPS", "compile_kernels", "default_workers", "group_of", "uncached_kernels"]

#: the groups handed to the workers, the slowest first (their compile times on the 2-core
#: machine, ibks mission: heave 18 s; sensors and plant 17 s, which share the rigid-body
#: derivative; navigation 16 s; control and mission 8 s)
GROUPS = ("heave", "sensors and plant", "navigation", "control and mission")

_MODULE_GROUPS = (
    ("buoyland.estimation.deck", "heave"),
    ("buoyland.estimation.navigation", "navigation"),
    ("buoyland.sensors", "sensors and plant"),
    ("buoyland.plant", "sensors and plant"),
)


def group_of(module: str) -> str:
    """The group of the kernels defined in ``module``."""
    for prefix, group in _MODULE_GROUPS:
        if module.startswith(prefix):
            return group
    return "control and mission"


def _nothing(*args: Any, **kws: Any) -> None:
    """What a skipped kernel runs (numba calls what ``_compile_for_args`` returns)."""


def _skip_other_groups(mine: str) -> Callable[[], None]:
    """In this worker, let out-parameter kernels of the other groups do nothing (uncompiled)
    when Python calls them; returns the call that undoes it (a worker takes several groups)."""
    from numba.core.dispatcher import Dispatcher

    compile_for_args = Dispatcher._compile_for_args

    def gated(self: Any, *args: Any, **kws: Any) -> Any:
        fn = self.py_func
        returns = fn.__annotations__.get("return", "not annotated")
        skip = (
            fn.__module__.startswith("buoyland.")
            and group_of(fn.__module__) != mine
            and returns in ("None", None)  # an out-parameter kernel: skipping it is harmless
        )
        return _nothing if skip else compile_for_args(self, *args, **kws)

    Dispatcher._compile_for_args = gated  # type: ignore[method-assign]

    def undo() -> None:
        Dispatcher._compile_for_args = compile_for_args  # type: ignore[method-assign]

    return undo


def _sea(n_frames: int, dt: float) -> Any:
    """A deck record with three components (Section 8-1's kind), for the heave filters."""
    import numpy as np

    t = np.arange(n_frames) * dt
    return (
        0.3 * np.sin(2 * np.pi * t / 7.0)
        + 0.2 * np.sin(2 * np.pi * t / 9.3 + 1.0)
        + 0.1 * (np.sin(2 * np.pi * t / 12.1 + 2.0))
    )


def _fly_heave(cfg: Any) -> None:
    """Run the heave filters the mission of ``cfg`` runs, on a synthetic sea, until each has
    made its frame calls."""
    import numpy as np

    from ..estimation.deck.bank import HeaveBank
    from ..estimation.deck.heave import HeaveSettings
    from ..estimation.deck.kalman import SpectralDeckBank
    from ..estimation.deck.predict import ArDeckBank
    from ..mission.autoland import MissionSettings

    dt = 0.1
    z = _sea(900, dt)  # 90 s: past every filter's start (at most 60 s of data)
    banks: list[Any] = [HeaveBank(1, dt, HeaveSettings())]
    model = MissionSettings.from_config(cfg).heave_model
    if model == "ar":
        banks.append(ArDeckBank(1, dt, order=40))
    elif model == "components":
        banks.append(SpectralDeckBank(1, dt))
    yes = np.ones(1, dtype=bool)
    banks[0].reset(yes)
    for zk in z:
        meas = np.array([zk])
        banks[0].frame(yes, meas)
        for bank in banks[1:]:
            bank.frame(yes, yes, meas)


def _work(group: str, scenario: str, controllers: Sequence[str], estimator: str | None,
          cfg: Any) -> tuple[str, float, str | None]:  # fmt: skip
    """One worker: compile ``group``'s kernels; returns the group, the seconds and the error
    that stopped it (None)."""
    import warnings

    warnings.simplefilter("ignore")  # skipped kernels leave zeros: the flight's arithmetic warns
    t0 = time.perf_counter()
    try:
        from ..config import with_overrides

        if group == "heave":
            _fly_heave(cfg)
        else:
            from .api import simulate

            undo = _skip_other_groups(group)
            try:
                short = with_overrides(cfg, {"simulation.max_time": 0.2})  # 20 control steps
                for controller in controllers:
                    simulate(scenario, controller, short, estimator=estimator)
            finally:
                undo()
    except Exception as exc:  # noqa: BLE001 - the run compiles what a worker did not
        return group, time.perf_counter() - t0, f"{type(exc).__name__}: {exc}"
    return group, time.perf_counter() - t0, None


def default_workers() -> int:
    """The compiling processes by default: the cores, at most one per group."""
    return max(1, min(os.cpu_count() or 1, len(GROUPS)))


def compile_kernels(
    cfg: Any,
    scenario: str = "mission",
    controllers: Sequence[str] = ("ibks",),
    estimator: str | None = None,
    workers: int | None = None,
    say: Callable[[str], None] | None = None,
    errors: list[str] | None = None,
) -> dict[str, float]:
    """Compile (into numba's cache) the kernels of a run of ``scenario`` with each of
    ``controllers``, in ``workers`` processes (default: the cores, at most one per group);
    returns the seconds each group took. ``say`` is told when each group is done; a group
    that stopped short is added to ``errors``. Ctrl-C stops the processes at once."""
    import multiprocessing as mp

    workers = max(1, min(workers or default_workers(), len(GROUPS)))
    groups = GROUPS if scenario == "mission" else GROUPS[1:]  # no heave filter elsewhere
    took: dict[str, float] = {}
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))
    try:
        pending = {pool.submit(_work, g, scenario, tuple(controllers), estimator, cfg)
                   for g in groups}  # fmt: skip
        while pending:  # waits of half a second: Ctrl-C is seen at once, not at the end
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for job in done:
                group, seconds, error = job.result()
                took[group] = seconds
                if error and errors is not None:
                    errors.append(f"{group}: {error}")
                if say is not None:
                    tail = f" (stopped: {error}; the run compiles the rest)" if error else ""
                    say(f"  {group}: {seconds:.0f} s{tail}")
    except BaseException:  # Ctrl-C: stop the compiling processes now, not after their group
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return took


def uncached_kernels() -> list[str]:
    """The buoyland kernels this process compiled instead of loading from the cache (cache
    misses), as ``module.name``: after :func:`compile_kernels`, a run of the same kind
    should add none."""
    import sys

    from numba.core.registry import CPUDispatcher

    seen: set[int] = set()
    missed: list[str] = []
    for name, module in list(sys.modules.items()):
        if not name.startswith("buoyland.") or module is None:
            continue
        for obj in vars(module).values():
            if isinstance(obj, CPUDispatcher) and id(obj) not in seen:
                seen.add(id(obj))
                if sum(obj.stats.cache_misses.values()):
                    missed.append(f"{obj.py_func.__module__}.{obj.py_func.__name__}")
    return sorted(set(missed))
