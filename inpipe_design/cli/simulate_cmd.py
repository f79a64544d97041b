"""``inpipe simulate``: the nonlinear closed loop over the configured scenarios (or one ad-hoc scenario)."""

from __future__ import annotations

import math
from typing import Annotated

import typer

from inpipe_design.cli.common import (
    ConfigArg,
    DebugOpt,
    JsonOpt,
    NoCacheOpt,
    OutOpt,
    SetOpt,
    emit,
    guarded,
    load,
    run_chain,
)
from inpipe_design.config.schema_control import Scenario
from inpipe_design.config.units import UnitParseError, parse_quantity
from inpipe_design.errors import ConfigError

__all__ = ["simulate", "adhoc_scenario"]

OpenLoopOpt = Annotated[bool, typer.Option("--open-loop", help="No feedback at all: the motors coast (zero "
                                                                "current), showing the open-loop instability.")]
AngleOpt = Annotated[str | None, typer.Option(help="Initial tilt with a unit, e.g. '20 deg'.", show_default=False)]
SpeedOpt = Annotated[str | None, typer.Option(help="Desired velocity with a unit, e.g. '0.3 m/s'.",
                                              show_default=False)]
DurationOpt = Annotated[str, typer.Option(help="Duration of the ad-hoc scenario, e.g. '10 s'.")]
TraceOpt = Annotated[bool, typer.Option("--trace", help="With --json: add each scenario's time series.")]


def _quantity(option: str, text: str, kind: str) -> float:
    try:
        return parse_quantity(text, kind)
    except UnitParseError as exc:
        raise ConfigError(f"{option} = {text!r}: {exc}") from None


def adhoc_scenario(phi0: str | None, psi0: str | None, velocity: str | None, duration: str) -> Scenario | None:
    """The scenario of ``--phi0 --psi0 --velocity`` (all three needed), or None when none is given."""
    given = {"--phi0": phi0, "--psi0": psi0, "--velocity": velocity}
    if all(v is None for v in given.values()):
        return None
    missing = [k for k, v in given.items() if v is None]
    if missing:
        raise ConfigError(f"{', '.join(missing)} missing: an ad-hoc scenario needs --phi0, --psi0 and --velocity, "
                          f"e.g. --phi0 '20 deg' --psi0 '-5 deg' --velocity '0.3 m/s'")
    values = {"phi0": _quantity("--phi0", phi0, "angle"), "psi0": _quantity("--psi0", psi0, "angle"),
              "velocity": _quantity("--velocity", velocity, "speed"),
              "duration": _quantity("--duration", duration, "time")}
    try:
        return Scenario.model_validate({"name": "adhoc", "source": "command line", **values}, context={"si": True})
    except Exception as exc:  # pydantic range errors -> one line naming the option
        first = exc.errors()[0] if hasattr(exc, "errors") else {"loc": ("?",), "msg": str(exc)}
        option = f"--{first['loc'][0]}" if first.get("loc") else "option"
        raise ConfigError(f"{option}: {first['msg'].removeprefix('Value error, ')}") from None


def simulate(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
             debug: DebugOpt = False, open_loop: OpenLoopOpt = False, phi0: AngleOpt = None, psi0: AngleOpt = None,
             velocity: SpeedOpt = None, duration: DurationOpt = "10 s", trace: TraceOpt = False,
             no_cache: NoCacheOpt = False) -> None:
    """Simulate the nonlinear robot with sensors, observer and the discrete LQR-PID controller (Fig. 12).

    Each scenario's criteria become pass/fail margins (exit 1 when one fails).
    """
    with guarded(debug):
        cfg = load(config, set_, out=out)
        scenario = adhoc_scenario(phi0, psi0, velocity, duration)
        if scenario is None and not open_loop and not trace:  # the design's own simulate step: shared cache
            result = run_chain(cfg, "simulate", no_cache=no_cache, figures=("simulate",) if out else ())["simulate"]
        else:  # a run of its own on the cached upstream steps
            from inpipe_design.pipeline.simulate import run_simulate

            done = run_chain(cfg, "simulate", include_last=False, no_cache=no_cache)
            result = run_simulate(cfg, done["drag"].payload, done["dynamics"].payload, done["lqr"].payload,
                                  done["pid"].payload, done["battery"].payload,
                                  scenarios=[scenario] if scenario else None, open_loop=open_loop,
                                  with_trace=trace)
        document = {"design": cfg.name, **result.to_json()}

        def text() -> str:
            s = result.summary
            drv = s["driver"]
            lines = [f"Closed-loop simulation of '{cfg.name}'" + (" (OPEN LOOP, motors coasting)" if open_loop else ""),
                     f"integrator: {s['integrator'].get('method')} rtol {s['integrator'].get('rtol'):.1e} atol "
                     f"{s['integrator'].get('atol'):.1e}, motor electrics {s['integrator'].get('motor_electrics')}",
                     *[f"supply {name}: V_s = {sup['supply_voltage_V']:.4g} V ({sup['supply_voltage_source']}), "
                       f"voltage limit V_s - V_0 = {sup['voltage_limit_V']:.4g} V"
                       for name, sup in s["supplies"].items()],
                     *([f"drag law: c = {s['drag_law']['coefficient_N_s2_per_m2']:.4g} N*s^2/m^2 at the pipe radius "
                        f"{s['drag_law']['pipe_radius_m']:.4g} m (sizing point "
                        f"{s['drag_law']['sizing_coefficient_N_s2_per_m2']:.4g} N*s^2/m^2 at "
                        f"{s['drag_law']['sizing_pipe_radius_m']:.4g} m; A k_B ratio "
                        f"{s['drag_law']['radius_ratio']:.4g})"] if s.get("drag_law") else []),
                     f"driver {drv['name']}: {drv['max_continuous_current_A']:.3g} A continuous per channel "
                     "(the RMS limit)"
                     + (f", {drv['peak_current_repetitive_A']:.3g} A repetitive peak (the peak limit)"
                        if drv.get("peak_current_repetitive_A") is not None else " (also the peak limit)"),
                     ""]
            header = (f"{'scenario':<13} {'supply':>6} {'phi0':>6} {'psi0':>6} {'V_d':>5} {'entry':>6} {'|rate|':>7} "
                      f"{'v_settle':>8} {'v_err':>6} {'V_pk':>5} {'I_pk':>5} {'I_rms':>5} {'slip':>5}  result")
            lines.append(header)
            for e in s["scenarios"]:
                m = e["metrics"]

                def num(value, spec):
                    return "  -  " if value is None or not math.isfinite(value) else format(value, spec)

                supply = "EoD" if e["supply"] == "end_of_discharge" else "nom"
                lines.append(f"{e['name']:<13} {supply:>6} {e['phi0_deg']:6.1f} {e['psi0_deg']:6.1f} "
                             f"{e['velocity_m_per_s']:5.2f} "
                             f"{num(m['band_entry_time_s'], '6.2f')} {num(m['body_rate_envelope_deg_per_s'], '7.2f')} "
                             f"{num(m['velocity_settling_time_s'], '8.2f')} {num(m['velocity_steady_error'], '6.3f')} "
                             f"{num(m['peak_voltage_V'], '5.2f')} {num(m['driver_current_peak_A'], '5.2f')} "
                             f"{num(m['driver_current_rms_A'], '5.2f')} {num(m['max_slip_ratio'], '5.2f')}"
                             f"  {'PASS' if e['passed'] else 'FAIL'}{'' if e['gate'] else ' (not gated)'}")
            lines.append("(supply: nom nominal, EoD end of discharge; entry: s into the attitude band for good; "
                         "|rate|: deg/s after it; v_settle: s; v_err: relative; V_pk: V; I_pk, I_rms: peak and RMS "
                         "current of the worst driver channel, A; slip: traction / (mu_s N))")
            lines += ["", f"{'scenario':<18} {'peak_tilt':>9} {'recovery':>8} {'tracking':>8} {'slip_pk':>7} "
                          f"{'I_pk':>5}  disturbance / conditions"]
            for e in s["scenarios"]:
                m = e["metrics"]
                d = e.get("disturbance") or {}
                what = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in d.items())
                conditions = [what] if what else []
                if e.get("estimate_error"):
                    conditions.append(f"estimate error phi {e['estimate_error']['phi_deg']:.3g} deg, psi "
                                      f"{e['estimate_error']['psi_deg']:.3g} deg")
                if e.get("reference") == "step":
                    conditions.append("step tilt reference")
                if e.get("pipe_radius_m") is not None and e["pipe_radius_m"] != (s.get("drag_law") or {}).get(
                        "pipe_radius_m"):
                    conditions.append(f"pipe radius {e['pipe_radius_m']:.4g} m")
                lines.append(f"{e['name']:<18} {num(m['peak_tilt_deg'], '9.2f')} {num(m['recovery_time_s'], '8.2f')} "
                             f"{num(m['tilt_tracking_error_deg'], '8.2f')} {num(m['peak_slip_ratio'], '7.2f')} "
                             f"{num(m['peak_driver_current_A'], '5.2f')}  {'; '.join(conditions)}")
            lines.append("(peak_tilt: deg, largest |phi|, |psi| from the disturbance start (t = 0 without one); "
                         "recovery: s from that start until both stay within the attitude band; tracking: deg, largest "
                         "|tilt - tilt reference| of the true state after the transient; slip_pk: traction / (mu_s N); "
                         "I_pk: A, worst driver channel)")
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="simulate.json",
             text=text, config=cfg)
