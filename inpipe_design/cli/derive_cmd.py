"""``inpipe derive``: the Lagrangian model, its equations of motion and the auxiliary matrices A2, B2."""

from __future__ import annotations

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
from inpipe_design.cli.render import steps_text

__all__ = ["derive"]

LatexOpt = Annotated[bool, typer.Option("--latex", help="Print the symbolic model as LaTeX instead of plain text.")]

_SECTIONS = (
    ("coordinates", "Generalized coordinates q"),
    ("wall_contact_g1", "Wall contact of wheel 1 (g_1 = 0 defines beta_1(phi, psi); c_*, s_* = cos, sin)"),
    ("wheel_angle_theta1", "Rolling without slip: wheel angle theta_1(q)"),
    ("arm_slope_beta1_phi", "Implicit arm slope d beta_1 / d phi = -g_phi / g_beta"),
    ("wheel_jacobian_J1_phi", "Wheel Jacobian J_1,phi = d theta_1 / d phi"),
    ("slip_jacobian_Jc1_psi", "Circumferential slip of wheel 1's contact, J_c1,psi = d v_c,1 / d psidot"),
    ("kinetic_energy_T", "Kinetic energy T"),
    ("potential_energy_V", "Potential energy V (V_i = K (s_i - s0)^2 / 2)"),
    ("lagrangian_L", "Lagrangian L = T - V (eq 1)"),
    ("generalized_forces_Q", "Generalized forces Q = J^T (tau - c_w theta_dot) + F_x e_x (eq 2)"),
    ("mass_matrix_M", "Equations of motion M(q) qddot = F (eq 2): M(q)"),
    ("forcing_F", "F(q, qdot, tau, F_x)"),
    ("beta_0", "Upright arm angle beta_0"),
    ("s_e", "Spring length at beta_0, s_e"),
    ("mass_matrix_M0", "M at the upright pose"),
    ("stiffness_matrix_d2V_dq2", "Stiffness d^2V/dq^2 at the upright pose"),
    ("slip_jacobian_Jc0", "Slip Jacobian J_c = d v_c / d qdot at the upright pose (friction damping C_f = "
                          "sum_i mu N_i / v_reg J_c,i^T J_c,i, numeric)"),
    ("A2", "A2 = d f2 / d x2 at x2 = 0 (eq 19)"),
    ("B2", "B2 = d f2 / d u at u = 0 (eq 19)"),
    ("C2", "C2 as printed in the paper (eq 20): outputs phidot and psi"),
)


def _render(value, latex: bool) -> str:
    if isinstance(value, list):
        if latex:
            rows = " \\\\\n".join(" & ".join(row) for row in value)
            return f"\\begin{{bmatrix}}\n{rows}\n\\end{{bmatrix}}"
        return "\n".join(f"  [{i},{j}] = {entry}" for i, row in enumerate(value) for j, entry in enumerate(row)
                         if entry != "0")
    return f"  {value}" if not latex else value


def _matrix_text(name: str, matrix) -> str:
    import numpy as np

    rows = [f"  [{', '.join(f'{v:11.5g}' for v in row)}]" for row in np.asarray(matrix)]
    return f"{name} =\n" + "\n".join(rows)


def derive(config: ConfigArg = None, set_: SetOpt = None, latex: LatexOpt = False, as_json: JsonOpt = False,
           out: OutOpt = None, no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Derive the robot's Lagrangian model and the auxiliary matrices A2, B2 of the stabilizer (eqs 1-3, 19-20)."""
    with guarded(debug):
        cfg = load(config, set_, out=out)
        results = run_chain(cfg, "dynamics", no_cache=no_cache, figures=("dynamics",) if out else ())
        result = results["dynamics"]
        document = {"design": cfg.name, **result.to_json()}

        def text() -> str:
            import numpy as np

            from inpipe_design.dynamics.model import load_model

            model = load_model()
            symbolic = model.symbolic_latex if latex else model.symbolic_text
            s = result.summary
            lines = [f"Dynamic model of '{cfg.name}' (docs/model.md), state x2 = {s['state_names']}, "
                     f"u = {s['input_names']}", ""]
            for key, title in _SECTIONS:
                lines += [f"{title}:", _render(symbolic[key], latex), ""]
            lines += ["Numbers for the design:", steps_text(result.steps), "",
                      _matrix_text("A2", s["A2"]), _matrix_text("B2", s["B2"]), _matrix_text("C2", s["C2"]), ""]
            def eig_text(values):
                return ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in values)

            if s["lateral_friction"]:
                friction = (f"with the lateral wheel friction (mu = {s['lateral_friction_coefficient']:.3g}, "
                            f"v_reg = {s['lateral_friction_velocity_m_per_s'] * 1e3:.3g} mm/s)")
            else:
                friction = "without lateral wheel friction (dynamics.lateral_friction: false)"
            lines += [f"open-loop eigenvalues of A2 {friction}: {eig_text(s['open_loop_eigenvalues'])}",
                      f"  upright pose {'UNSTABLE' if s['unstable'] else 'stable'} in open loop, largest real part "
                      f"{s['max_eigenvalue_real_1_per_s']:.4g} 1/s",
                      f"open-loop eigenvalues of A2 without the lateral friction: "
                      f"{eig_text(s['open_loop_eigenvalues_without_friction'])}",
                      f"  upright pose {'UNSTABLE' if s['unstable_without_friction'] else 'stable'} in open loop, "
                      f"largest real part {s['max_eigenvalue_real_without_friction_1_per_s']:.4g} 1/s"
                      + ("; the LQR is designed on this A2 (docs/model.md, section 7b)" if s["lateral_friction"]
                         else ""),
                      f"controllability rank {s['controllability_rank']}/4"
                      f" ({'controllable' if s['controllable'] else 'NOT controllable'}), observability rank "
                      f"{s['observability_rank']}/4 with the paper's C2",
                      f"tilt stiffness {s['tilt_stiffness_N_m_per_rad']:.5g} N*m/rad at H = "
                      f"{s['pipe_radius_m'] * 1e3:.1f} mm: upright pose "
                      f"{'UNSTABLE' if s['unstable'] else 'stable'} in open loop"
                      + (" (with the lateral friction)" if s["lateral_friction"] else "")]
            if s["lateral_friction"]:
                hold = s["friction_holding_moment_N_m"]
                lines.append(f"lateral friction at the Coulomb limit holds up to {hold[0]:.3g} N*m in pitch and "
                             f"{hold[1]:.3g} N*m in yaw (wall press N = "
                             f"{', '.join(f'{n:.4g}' for n in s['wheel_normal_force_N'])} N)")
            if s["unstable_radius_range_m"]:
                lo, hi = s["unstable_radius_range_m"]
                lines.append(f"unstable for H in [{lo * 1e3:.1f}, {hi * 1e3:.1f}] mm of the radius range")
            if not s["is_equilibrium"]:
                lines.append(f"note: phi = psi = 0, u = 0 is not an equilibrium here (residual generalized force "
                             f"{np.round(s['equilibrium_residual'], 6).tolist()}): inclination or centre-of-mass "
                             f"offset; A2, B2 are the exact Jacobians at that point")
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="derive.json",
             text=text, config=cfg)
