"""Margins of the spring step: rolling without slip, chosen vs required stiffness, coil and pin strength."""

from __future__ import annotations

from inpipe_design.calc.pins import PinCheck
from inpipe_design.calc.spring import SpringCharacterization
from inpipe_design.calc.spring_design import ExtensionSpringSizing
from inpipe_design.verify.margins import Margin, at_least, at_most

__all__ = ["spring_margins", "spring_design_margins", "pin_margins"]


def spring_margins(result: SpringCharacterization) -> list[Margin]:
    """Rolling margin (>= 1) and chosen vs required stiffness (paper eqs 6, 16).

    ``spring.stiffness`` is a margin only when the design chose K (``spring.stiffness`` set): left unset, the
    design uses K_required itself, so comparing it with itself could never fail; it is then information in the
    summary (``stiffness_chosen_is_required``), not a gate.
    """
    soft = result.stiffness_chosen_N_per_m < result.stiffness_required_N_per_m
    too_soft = (f"the spring is too soft: spring.stiffness = {result.stiffness_chosen_N_per_m:.5g} N/m is below "
                f"K_required = "
                f"{result.stiffness_required_N_per_m:.5g} N/m, the maximum of G(H) at H = "
                f"{result.worst_case_pipe_radius_m * 1e3:.4g} mm (paper eq 16)") if soft else ""
    margins = [
        at_least("spring.rolling_margin", result.min_rolling_margin, 1.0, "1",
                 source="paper eq 6 (mu_s N_available / f_s, minimum over the radius range)",
                 description=f"top wheel rolls without slip; worst at H = "
                             f"{result.min_rolling_margin_pipe_radius_m:.4g} m",
                 cause=too_soft),
    ]
    if not result.stiffness_chosen_is_required:
        margins.append(at_least(
            "spring.stiffness", result.stiffness_chosen_N_per_m, result.stiffness_required_N_per_m, "N/m",
            source="paper eq 16 (K >= max G)",
            description="chosen spring rate (spring.stiffness) vs the maximum of G over the radius range"))
    return margins


def spring_design_margins(sizing: ExtensionSpringSizing, free_length: float) -> list[Margin]:
    """The sized extension spring: body and hook stresses within their allowables, at least one body coil, fits
    the anchors.

    ``free_length`` is the anchor distance s0 [m] at which the spring carries no tension; a spring
    whose shortest free length (ordinary full-loop hooks) exceeds it would be slack there.
    """
    wire = f"d = {sizing.wire_diameter_m * 1e3:.3g} mm, D = {sizing.mean_coil_diameter_m * 1e3:.4g} mm"
    cause = sizing.shortfall  # set when no preferred wire meets the body and hook stresses
    return [
        at_most("spring.design.shear_stress", sizing.shear_stress_Pa, sizing.allowable_shear_stress_Pa, "Pa",
                source="Shigley sec 10-2 (Wahl factor), Tables 10-4 and 10-7",
                description=f"peak body shear stress of the {sizing.material} spring ({wire}) vs "
                            f"{sizing.allowable_fraction:g} S_ut"
                            + ("" if sizing.stress_ok else "; no preferred wire size meets it"), cause=cause),
        at_most("spring.design.hook_bending_stress", sizing.hook_bending_stress_Pa,
                sizing.allowable_hook_bending_stress_Pa, "Pa",
                source="Shigley sec 10-11 (hook point A), Table 10-7 (end bending)",
                description=f"bending at point A of the full-loop hook ({wire})", cause=cause),
        at_most("spring.design.hook_torsion_stress", sizing.hook_torsion_stress_Pa,
                sizing.allowable_hook_torsion_stress_Pa, "Pa",
                source="Shigley sec 10-11 (hook point B, C2 = 4), Table 10-7 (end torsion)",
                description=f"torsion at the hook's bend B ({wire})", cause=cause),
        at_least("spring.design.body_coils", sizing.body_coils, 1.0, "1",
                 source="Shigley sec 10-11 (N_b = N_a - G/E)",
                 description="a very stiff rate leaves less than one body coil: no coil spring has it"),
        at_most("spring.design.free_length", sizing.free_length_full_loops_m, free_length, "m",
                source="Shigley sec 10-11 (L_0 = 2 (D - d) + d (N_b + 1))",
                description="free length inside full-loop hooks vs the anchor distance s0 at zero tension "
                            "(longer hooks can make up a shortfall, not an excess)"),
    ]


def pin_margins(pin: PinCheck) -> list[Margin]:
    """Anchor pin in double shear and in mid-span bending vs the yield strength of its material."""
    return [
        at_most("spring.pins.shear_stress", pin.shear_stress_Pa, pin.shear_yield_strength_Pa, "Pa",
                source="double shear; S_sy = 0.577 S_y (von Mises)",
                description=f"anchor pin ({pin.material}) under the peak spring force {pin.force_N:.4g} N"),
        at_most("spring.pins.bending_stress", pin.bending_stress_Pa, pin.yield_strength_Pa, "Pa",
                source="simply supported pin, load at mid-span: M = F L / 4, sigma = 32 M / (pi d^3)",
                description=f"anchor pin ({pin.material}) under the peak spring force {pin.force_N:.4g} N"),
    ]
