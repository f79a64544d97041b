"""``inpipe spring``: spring stiffness characterization (paper section III.A)."""

from __future__ import annotations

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
from inpipe_design.cli.render import steps_text

__all__ = ["spring"]


def spring(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
           no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Spring stiffness so the wheels roll without slip over the whole pipe-radius range (eqs 6-17)."""
    with guarded(debug):
        cfg = load(config, set_, out=out)
        results = run_chain(cfg, "spring", no_cache=no_cache, figures=("spring",) if out else ())
        result = results["spring"]
        document = {"design": cfg.name, **result.to_json()}

        def text() -> str:
            s = result.summary
            lines = [
                f"Spring characterization of '{cfg.name}' over H = {s['pipe_radius_min_m'] * 1e3:.1f}"
                f" .. {s['pipe_radius_max_m'] * 1e3:.1f} mm",
                "",
                steps_text(result.steps),
                "",
                f"K_required = {s['stiffness_required_N_per_m']:.5g} N/m at H = "
                f"{s['worst_case_pipe_radius_m'] * 1e3:.2f} mm; chosen K = {s['stiffness_chosen_N_per_m']:.5g} N/m",
            ]
            design = s.get("spring_design")
            if design:
                lines.append(
                    f"Spring ({design['material']}): wire d = {design['wire_diameter_m'] * 1e3:.3g} mm, "
                    f"D = {design['mean_coil_diameter_m'] * 1e3:.4g} mm, N_a = {design['active_coils']:.3g}, "
                    f"L_0 = {design['free_length_full_loops_m'] * 1e3:.4g} mm, peak force "
                    f"{design['peak_force_N']:.5g} N, tau = {design['shear_stress_Pa'] / 1e6:.4g} MPa")
            pins = s.get("pins")
            if pins:
                lines.append(
                    f"Pins ({pins['material']}): shear {pins['shear_stress_Pa'] / 1e6:.4g} MPa, bending "
                    f"{pins['bending_stress_Pa'] / 1e6:.4g} MPa (yield {pins['yield_strength_Pa'] / 1e6:.4g} MPa)")
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="spring.json",
             text=text, config=cfg)
