"""The parallel first compile (issue 13, cold start): each worker compiles its own group
and nothing else, and the groups together hold every kernel the mission calls.

Both run in a fresh interpreter, where no kernel is in memory yet: the on-disk cache is
warm (the suite has flown the mission), so loading stands in for compiling and the tests
take seconds. What they check is which kernels each process asked for.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from buoyland.sim.warmup import GROUPS, group_of

_REPORT = """
import json, sys
from numba.core.registry import CPUDispatcher

def signatures():
    out = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("buoyland.") and module is not None:
            for obj in vars(module).values():
                if isinstance(obj, CPUDispatcher):
                    key = obj.py_func.__module__ + "." + obj.py_func.__name__
                    out[key] = sorted(str(s) for s in obj.signatures)
    return out
"""


def _run(body: str) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", _REPORT + body], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_modules_fall_in_the_documented_groups():
    assert group_of("buoyland.estimation.navigation") == "navigation"
    assert group_of("buoyland.estimation.deck.bank") == "heave"
    assert group_of("buoyland.estimation.deck.kalman") == "heave"
    assert group_of("buoyland.plant.dynamics") == group_of("buoyland.sensors.models")
    assert group_of("buoyland.control.backstepping") == "control and mission"
    assert set(map(group_of, ["buoyland.mission.autoland", "buoyland.plant.sea"])) <= set(GROUPS)


def test_a_worker_compiles_only_its_group():
    """The navigation worker flies the short mission with the other groups' out-parameter
    kernels skipped: the EKF kernel gets its signature, the sensors, plant, controller,
    allocation and heave kernels none."""
    got = _run("""
from buoyland.sim.warmup import _work
from buoyland.config import load_config
group, seconds, error = _work("navigation", "mission", ("ibks",), "ekf", load_config(None))
assert error is None, error
print(json.dumps(signatures()))
""")
    assert got["buoyland.estimation.navigation.navigate_batch"]
    for other in (
        "buoyland.sensors.models.measure_batch",
        "buoyland.plant.dynamics.step_batch",
        "buoyland.control.backstepping.backstepping_batch",
        "buoyland.control.allocation.allocate_nonlinear_batch",
        "buoyland.estimation.deck.bank.heave_frame_batch",
    ):
        assert got.get(other, []) == [], other


@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["thesis", "components"])
def test_the_groups_hold_every_kernel_the_mission_calls(strategy):
    """Every group's work, one after the other in one process, then the whole mission (94 s
    simulated, to touchdown): the mission asks for no kernel signature the groups did not
    (a missing one would compile in the run, after the workers)."""
    got = _run(f"""
from buoyland.sim.warmup import GROUPS, _work
from buoyland.config import load_config, with_overrides
from buoyland.sim import simulate
cfg = with_overrides(load_config(None), {{"mission.deck_strategy": "{strategy}"}})
for g in GROUPS:
    assert _work(g, "mission", ("ibks",), "ekf", cfg)[2] is None, g
before = signatures()
result = simulate(config=cfg)
assert result.summary["outcome"] == "landed", result.summary["outcome"]
after = signatures()
print(json.dumps({{k: v for k, v in after.items() if v != before.get(k, [])}}))
""")
    assert got == {}


def test_the_compile_command_hands_the_mission_to_the_workers(monkeypatch):
    """`buoyland compile` (the set-up's last step): on a cold cache it compiles the mission
    with the estimators for the three mission controllers, in the processes asked for; on a
    warm one it says so and compiles nothing unless --force; a bad --config is exit 2."""
    from click.testing import CliRunner

    from buoyland.cli import main
    from buoyland.core import jitcache as _jitcache
    from buoyland.sim import warmup as _warmup

    calls = []

    def fake(cfg, scenario, controllers, estimator, workers=None, say=None, errors=None):
        calls.append((scenario, tuple(controllers), estimator, workers))
        say("  heave: 1 s")
        return {"heave": 1.0}

    monkeypatch.setattr(_warmup, "compile_kernels", fake)
    monkeypatch.setattr(_jitcache, "cache_is_cold", lambda: True)
    monkeypatch.setattr(_jitcache, "mark_complete", lambda folder: 93)  # no record written
    done = CliRunner().invoke(main, ["compile", "--workers", "3"])
    assert done.exit_code == 0, done.output
    assert calls == [("mission", ("lin", "bks", "ibks"), "ekf", 3)]
    assert "1 groups (93 kernels) compiled" in done.output
    done = CliRunner().invoke(main, ["compile", "--controller", "ibks"])
    assert calls[-1][:2] == ("mission", ("ibks",))
    monkeypatch.setattr(_jitcache, "cache_is_cold", lambda: False)
    done = CliRunner().invoke(main, ["compile"])
    assert done.exit_code == 0 and "already compiled" in done.output and len(calls) == 2
    done = CliRunner().invoke(main, ["compile", "--force"])
    assert len(calls) == 3
    done = CliRunner().invoke(main, ["compile", "--config", "/nonexistent/x.toml"])
    assert done.exit_code == 2 and "x.toml" in done.output and len(calls) == 3
