"""Property test over the config schema (issue 18): any one field of the default parameter
set mutated to an arbitrary value either validates and flies, or is refused with exit
status 2 naming the field; never a traceback, never NaN in an output."""

from __future__ import annotations

import json
import math

import pytest
import tomli_w
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from buoyland.cli import main
from buoyland.config import Config, to_dict


def _leaves(d: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in d.items():
        if isinstance(v, dict):
            out += _leaves(v, f"{prefix}{k}.")
        elif not isinstance(v, list):
            out.append(prefix + k)
    return out


FIELDS = sorted(_leaves(to_dict(Config())))
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e308, 2.5, 100.0]),
)


def _no_constants(name: str) -> None:
    raise AssertionError(f"non-JSON constant {name}")


@pytest.mark.slow
@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(field=st.sampled_from(FIELDS), value=VALUES)
def test_a_mutated_field_flies_or_is_refused_by_name(tmp_path_factory, field, value):
    data = to_dict(Config())
    node = data
    *parents, leaf = field.split(".")
    for p in parents:
        node = node[p]
    node[leaf] = value
    if field != "simulation.max_time":
        data["simulation"]["max_time"] = 0.3  # a short flight: the property is about inputs
    tmp = tmp_path_factory.mktemp("prop")
    path = tmp / "c.toml"
    try:
        path.write_text(tomli_w.dumps(data))
    except (ValueError, TypeError):  # a value TOML cannot hold (NaN is fine, 2**70 is not)
        return
    out = tmp / "run"
    r = CliRunner().invoke(main, ["simulate", "--scenario", "preliminary", "--config",
                                  str(path), "--out", str(out), "--quiet"])  # fmt: skip
    assert r.exception is None or isinstance(r.exception, SystemExit), (field, value, r.output)
    assert "Traceback" not in r.output
    if r.exit_code == 0:
        summary = json.loads((out / "summary.json").read_text(), parse_constant=_no_constants)
        assert math.isfinite(summary["simulated_time_s"])
    else:
        assert r.exit_code == 2, (field, value, r.output)
        assert field in r.output, (field, value, r.output)
        assert not out.exists()
