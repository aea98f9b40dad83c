"""How many threads numba's parallel kernels use, chosen from what the machine has free.

numba's OpenMP threads wait for each other at the end of every parallel kernel; when another
process holds a core, the thread on that core arrives late at every barrier, and a batch of
small kernels per control step slows several-fold (measured in ``docs/design.md``, "Threads on
a busy machine"). :class:`ThreadGovernor` measures the CPU time that other processes use
(``/proc/stat`` minus this process's own) about once a second and sets the thread count to
the cores they leave free, between 1 and the count the run started with.

``BUOYLAND_THREADS`` sets it: ``auto`` (the default) adapts; a number fixes the count (and
``NUMBA_NUM_THREADS`` still caps it, as numba reads it at start).
"""

from __future__ import annotations

import os
import time

__all__ = ["ThreadGovernor", "other_cpu_load", "threads_setting", "numba_environment_problem"]

#: the threading layers numba knows (``NUMBA_THREADING_LAYER``)
NUMBA_LAYERS = ("default", "safe", "threadsafe", "forksafe", "omp", "tbb", "workqueue")


def numba_environment_problem() -> str | None:
    """What is wrong with numba's own environment variables, before numba reads them: it
    raises a bare ValueError at import for ``NUMBA_NUM_THREADS=0``, at the first parallel
    kernel for an unknown ``NUMBA_THREADING_LAYER``, and starts 99999 threads for
    ``NUMBA_NUM_THREADS=99999``. None when they are fine or unset."""
    most = 4 * (os.cpu_count() or 1)
    raw = os.environ.get("NUMBA_NUM_THREADS")
    if raw is not None and raw.strip():
        try:
            n = int(raw)
        except ValueError:
            n = 0
        if not 1 <= n <= most:
            return (f"NUMBA_NUM_THREADS={raw}: must be a whole number 1..{most} (four times "
                    "this machine's cores), or unset")  # fmt: skip
    layer = os.environ.get("NUMBA_THREADING_LAYER")
    if layer is not None and layer.strip() and layer.strip().lower() not in NUMBA_LAYERS:
        return (f"NUMBA_THREADING_LAYER={layer}: must be one of {', '.join(NUMBA_LAYERS)}, "
                "or unset")  # fmt: skip
    return None

#: the last count a governor chose in this process and when (monotonic s): the next run starts
#: there if it is recent, instead of a second at the full count on a busy machine
_LAST: dict[str, float] = {"threads": 0.0, "at": -1e9}
RECENT_S = 10.0
FIRST_LOOK_S = 0.2


def _busy_ticks() -> int | None:
    """Busy CPU ticks of the whole machine since boot (``/proc/stat``), or None."""
    try:
        with open("/proc/stat", "rb") as fh:
            parts = fh.readline().split()
    except OSError:
        return None
    if not parts or parts[0] != b"cpu":
        return None
    v = [int(x) for x in parts[1:]]
    idle = v[3] + (v[4] if len(v) > 4 else 0)  # idle + iowait
    return sum(v[:8]) - idle  # user nice system idle iowait irq softirq steal


class _Sampler:
    def __init__(self) -> None:
        self.hz = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
        self.last = self._now()

    def _now(self) -> tuple[float, int | None, float]:
        t = os.times()
        return time.monotonic(), _busy_ticks(), t.user + t.system

    def others(self) -> float | None:
        """Cores' worth of CPU the other processes used since the last call."""
        now = self._now()
        (w0, b0, c0), (w1, b1, c1) = self.last, now
        self.last = now
        if b0 is None or b1 is None or w1 - w0 <= 0:
            return None
        return max(0.0, ((b1 - b0) / self.hz - (c1 - c0)) / (w1 - w0))


def other_cpu_load(interval: float = 0.5) -> float | None:
    """Cores' worth of CPU used by other processes over ``interval`` seconds; None where
    ``/proc/stat`` is not there."""
    s = _Sampler()
    time.sleep(interval)
    return s.others()


def threads_setting() -> int | None:
    """``BUOYLAND_THREADS``: None for ``auto`` (the default), else the fixed count, at
    least 1 (at most the machine's threads, where it is used).

    Raises
    ------
    ValueError
        For a value that is neither ``auto`` nor a whole number from 1 (the message names
        the variable and the rule; the command line exits 2 with it).
    """
    setting = os.environ.get("BUOYLAND_THREADS", "auto").strip().lower()
    if setting == "auto":
        return None
    try:
        value = int(setting)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"BUOYLAND_THREADS={setting!r}: must be 'auto' or a whole number of "
                         "threads from 1")  # fmt: skip
    return value


class ThreadGovernor:
    """Adapts numba's thread count to the free cores while a run goes on.

    Parameters
    ----------
    period_s : float
        How often to look (wall seconds); the first look comes after 0.2 s.
    """

    def __init__(self, period_s: float = 1.0) -> None:
        import numba

        self.numba = numba
        self.start_threads = numba.get_num_threads()
        wanted = threads_setting()
        self.fixed: int | None = None
        if wanted is not None:
            self.fixed = min(wanted, numba.config.NUMBA_NUM_THREADS)
            numba.set_num_threads(self.fixed)
        self.period = period_s
        self.sampler = _Sampler()
        now = time.monotonic()
        self.next_check = now + FIRST_LOOK_S
        if self.fixed is None and self.start_threads > 1 and now - _LAST["at"] < RECENT_S:
            numba.set_num_threads(int(min(self.start_threads, max(1, _LAST["threads"]))))
        self.threads = numba.get_num_threads()
        self.changes = 0

    def check(self) -> None:
        """Look at the machine if a period has passed; cheap otherwise."""
        if self.fixed is not None or self.start_threads <= 1:
            return
        now = time.monotonic()
        if now < self.next_check:
            return
        self.next_check = now + self.period
        others = self.sampler.others()
        if others is None:
            return
        cores = os.cpu_count() or 1
        free = max(1, min(self.start_threads, int(round(cores - others))))
        _LAST["threads"], _LAST["at"] = free, now
        if free != self.threads:
            self.numba.set_num_threads(free)
            self.threads = free
            self.changes += 1

    def close(self) -> None:
        """Give the run's starting count back."""
        if self.numba.get_num_threads() != self.start_threads:
            self.numba.set_num_threads(self.start_threads)
