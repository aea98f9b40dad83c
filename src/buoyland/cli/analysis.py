"""``buoyland analysis``: linear stability analysis of the designed loops."""

from __future__ import annotations

from pathlib import Path

import click

from ..config import ConfigError, load_config
from ..core.files import (
    strict_json,
    write_text_atomic,
)
from ._common import (
    FiniteRange,
    _fail,
    _writable_folder,
    config_option,
)
from ._main import main


@main.group()
def analysis() -> None:
    """Linear analysis of the designed loops (python-control)."""


@analysis.command("margins", short_help="Stability margins of the designed loops.")
@config_option
@click.option(
    "--camera-delay",
    type=FiniteRange(min=0.0, max=2.0),
    default=None,
    help="Delay (s) on the velocity measurement [default: sensors.camera_delay].",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("buoyland-out/analysis"),
    show_default=True,
    help="Output folder.",
)
def analysis_margins(config_path: Path | None, camera_delay: float | None, out: Path) -> None:
    """Reproduce the Section 9-8 delay-margin example and analyse the project's own loops.

    Prints closed-loop poles and stability margins (gain, phase, delay) of each axis chain
    broken at the plant input, and of the horizontal loops broken at the velocity measurement;
    writes bode_9_8.png (Fig. 9-16), bode_loops.png and margins.json.
    """


    from ..analysis import (
        CHAINS,
        axis_loop,
        closed_loop_poles,
        margins,
        section_9_8_loop,
        velocity_loop,
    )
    from ..report.figures import bode_figure

    try:
        cfg = load_config(config_path)
    except ConfigError as exc:
        _fail(str(exc))
    delay = cfg.sensors.camera_delay if camera_delay is None else camera_delay
    _writable_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    ex = section_9_8_loop()
    m98 = margins(ex)
    click.echo(
        "Section 9-8 example (inner roll loop wn 3 rad/s, zeta 0.7; outer gain -0.2 rad/(m/s)):"
    )
    click.echo(
        f"  phase margin {m98.phase_margin_deg:.2f} deg at {m98.crossover_rad_s:.3f} rad/s, "
        f"delay margin {m98.delay_margin_s:.3f} s (thesis: 0.338 s)"
    )
    bode_figure(
        {"Section 9-8 example": ex},
        out / "bode_9_8.png",
        "Fig. 9-16: open loop of the Section 9-8 example",
    )
    report: dict = {"section_9_8": m98.as_dict(), "input_loops": {}, "velocity_loops": {}}
    click.echo(
        "\nProject loops broken at the plant input "
        "(linear controller gains, motor lag of Eq. 7-123):"
    )
    click.echo(
        f"  {'chain':13} {'GM':>8} {'PM (deg)':>9} {'wc (rad/s)':>11} {'DM (s)':>8}"
        "  closed-loop poles"
    )
    loops = {}
    for ch in CHAINS:
        loop = axis_loop(cfg, ch, actuator=True)
        loops[f"{ch} (input)"] = loop
        m = margins(loop)
        poles = closed_loop_poles(cfg, ch, actuator=True)
        report["input_loops"][ch] = {**m.as_dict(), "poles": [[p.real, p.imag] for p in poles]}
        ptxt = ", ".join(
            f"{p.real:.2f}{p.imag:+.2f}j" if abs(p.imag) > 1e-9 else f"{p.real:.2f}" for p in poles
        )
        click.echo(
            f"  {ch:13} {m.gain_margin:8.3f} {m.phase_margin_deg:9.2f} {m.crossover_rad_s:11.3f} "
            f"{m.delay_margin_s:8.4f}  {ptxt}{'' if m.stable else '  UNSTABLE'}"
        )
    click.echo(
        "\nHorizontal loops broken at the velocity measurement (vision), "
        f"with and without a {delay:g} s delay:"
    )
    for ch in ("lateral", "longitudinal"):
        m0 = margins(velocity_loop(cfg, ch))
        md = margins(velocity_loop(cfg, ch, delay=delay))
        loops[f"{ch} (velocity)"] = velocity_loop(cfg, ch)
        report["velocity_loops"][ch] = {"no_delay": m0.as_dict(), f"delay_{delay:g}s": md.as_dict()}
        verdict = "stable" if md.stable else "UNSTABLE (a closed-loop pole in the right half-plane)"
        click.echo(
            f"  {ch:13} PM {m0.phase_margin_deg:6.2f} deg, delay margin {m0.delay_margin_s:.3f} s; "
            f"with the delay: PM {md.phase_margin_deg:6.2f} deg, "
            f"delay margin left {md.delay_margin_s:.3f} s: {verdict}"
        )
    bode_figure(loops, out / "bode_loops.png", "Open loops of the linear cascaded controller")
    write_text_atomic(out / "margins.json", strict_json(report) + "\n")
    click.echo(f"\nwrote bode_9_8.png, bode_loops.png, margins.json to {out}/")


