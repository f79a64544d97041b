"""Sizing a real helical extension spring for a rate K and a peak force F (beyond the paper).

Formulas (Shigley 9th ed., sections 10-2, 10-3 and 10-11; docs/spring.md):

* spring index C = D / d, mean coil diameter D = C d;
* rate K = G d^4 / (8 D^3 N_a), so the active coils are N_a = G d^4 / (8 D^3 K);
* Wahl factor K_W = (4C - 1) / (4C - 4) + 0.615 / C, body shear stress tau = K_W 8 F D / (pi d^3);
* allowable body stress tau_allow = f S_ut(d), S_ut = A / d^m (Table 10-4), f from Table 10-7;
* extension spring with ordinary (machine) full-loop hooks: body coils N_b = N_a - G / E,
  body length L_b = d (N_b + 1), free length inside the loops L_0 = 2 (D - d) + L_b;
* the hooks (Shigley sec 10-11), where extension springs usually break: bending at A,
  sigma_A = F [K_A 16 D / (pi d^3) + 4 / (pi d^2)], K_A = (4 C1^2 - C1 - 1) / (4 C1 (C1 - 1)), C1 = 2 r1 / d = C
  for a full loop (r1 = D / 2); torsion at the bend B, tau_B = K_B 8 F D / (pi d^3), K_B = (4 C2 - 1) / (4 C2 - 4),
  C2 = 2 r2 / d taken at :data:`HOOK_BEND_INDEX` = 4, the tightest bend Shigley recommends (C2 > 4), so the
  worst case; allowables from Table 10-7 (end bending, end torsion fractions of S_ut).

The wire is the smallest preferred diameter whose body and hook stresses are within their allowables; when none is,
the largest wire the material data covers is reported with ``stress_ok = False`` (a failed margin,
not an exception). Pure functions on SI floats.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from inpipe_design.calc.materials import PREFERRED_WIRE_DIAMETERS_M, SpringWireMaterial
from inpipe_design.calc.steps import CalcStep

__all__ = [
    "HOOK_BEND_INDEX",
    "wahl_factor",
    "hook_bending_factor",
    "hook_torsion_factor",
    "hook_bending_stress",
    "hook_torsion_stress",
    "spring_rate",
    "active_coils",
    "coil_shear_stress",
    "body_coils",
    "body_length",
    "free_length_full_loops",
    "ExtensionSpringSizing",
    "size_extension_spring",
    "size_extension_springs",
]


def wahl_factor(spring_index):
    """Wahl stress-correction factor K_W = (4C - 1)/(4C - 4) + 0.615/C [-] (Shigley sec 10-2).

    Parameters
    ----------
    spring_index : float or array_like
        Spring index C = D / d [-].

    Returns
    -------
    float or numpy.ndarray
        Wahl factor K_W [-].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-2.
    """
    c = np.asarray(spring_index, dtype=float)
    return (4.0 * c - 1.0) / (4.0 * c - 4.0) + 0.615 / c


#: C2 = 2 r2 / d of the hook's bend at B [-]: Shigley sec 10-11 recommends C2 > 4; 4 is the worst allowed case.
HOOK_BEND_INDEX = 4.0


def hook_bending_factor(loop_index):
    """Curvature factor in bending at hook point A, K_A = (4 C1^2 - C1 - 1) / (4 C1 (C1 - 1)) [-] (Shigley 10-11).

    Parameters
    ----------
    loop_index : float or array_like
        Loop index C1 = 2 r1 / d [-] (= C for a full loop).

    Returns
    -------
    float or numpy.ndarray
        Bending curvature factor K_A [-].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-11.
    """
    c1 = np.asarray(loop_index, dtype=float)
    return (4.0 * c1**2 - c1 - 1.0) / (4.0 * c1 * (c1 - 1.0))


def hook_torsion_factor(bend_index):
    """Curvature factor in torsion at hook point B, K_B = (4 C2 - 1) / (4 C2 - 4) [-] (Shigley sec 10-11).

    Parameters
    ----------
    bend_index : float or array_like
        Bend index C2 = 2 r2 / d [-].

    Returns
    -------
    float or numpy.ndarray
        Torsion curvature factor K_B [-].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-11.
    """
    c2 = np.asarray(bend_index, dtype=float)
    return (4.0 * c2 - 1.0) / (4.0 * c2 - 4.0)


def hook_bending_stress(force, mean_diameter, wire_diameter):
    """Bending + tension at A of a full-loop hook, sigma_A = F [K_A 16 D/(pi d^3) + 4/(pi d^2)] [Pa], C1 = D/d.

    Parameters
    ----------
    force : float or array_like
        Spring force F [N].
    mean_diameter : float or array_like
        Mean coil diameter D [m].
    wire_diameter : float or array_like
        Wire diameter d [m].

    Returns
    -------
    float or numpy.ndarray
        Hook stress sigma_A [Pa].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-11 (hook point A).
    """
    k_a = hook_bending_factor(mean_diameter / wire_diameter)
    return force * (k_a * 16.0 * mean_diameter / (np.pi * wire_diameter**3) + 4.0 / (np.pi * wire_diameter**2))


def hook_torsion_stress(force, mean_diameter, wire_diameter, bend_index=HOOK_BEND_INDEX):
    """Torsion at the hook's bend B, tau_B = K_B 8 F D / (pi d^3) [Pa] (Shigley sec 10-11).

    Parameters
    ----------
    force : float or array_like
        Spring force F [N].
    mean_diameter : float or array_like
        Mean coil diameter D [m].
    wire_diameter : float or array_like
        Wire diameter d [m].
    bend_index : float, optional
        Bend index C2 = 2 r2 / d [-]; default :data:`HOOK_BEND_INDEX` (4, the worst case Shigley allows).

    Returns
    -------
    float or numpy.ndarray
        Hook torsion stress tau_B [Pa].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-11 (hook point B).
    """
    return hook_torsion_factor(bend_index) * 8.0 * force * mean_diameter / (np.pi * wire_diameter**3)


def spring_rate(shear_modulus, wire_diameter, mean_diameter, active_coils_count):
    """Rate of a helical spring K = G d^4 / (8 D^3 N_a) [N/m] (Shigley sec 10-3).

    Parameters
    ----------
    shear_modulus : float or array_like
        Shear modulus G of the wire [Pa].
    wire_diameter : float or array_like
        Wire diameter d [m].
    mean_diameter : float or array_like
        Mean coil diameter D [m].
    active_coils_count : float or array_like
        Number of active coils N_a [-].

    Returns
    -------
    float or numpy.ndarray
        Spring rate K [N/m].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-3.
    """
    return shear_modulus * wire_diameter**4 / (8.0 * mean_diameter**3 * active_coils_count)


def active_coils(shear_modulus, wire_diameter, mean_diameter, stiffness):
    """Active coils N_a = G d^4 / (8 D^3 K) [-] for a rate K [N/m] (Shigley sec 10-3, solved for N_a).

    Parameters
    ----------
    shear_modulus : float or array_like
        Shear modulus G of the wire [Pa].
    wire_diameter : float or array_like
        Wire diameter d [m].
    mean_diameter : float or array_like
        Mean coil diameter D [m].
    stiffness : float or array_like
        Spring rate K [N/m].

    Returns
    -------
    float or numpy.ndarray
        Number of active coils N_a [-].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-3.
    """
    return shear_modulus * wire_diameter**4 / (8.0 * mean_diameter**3 * stiffness)


def coil_shear_stress(force, mean_diameter, wire_diameter):
    """Peak body shear stress tau = K_W 8 F D / (pi d^3) [Pa] with the Wahl factor (Shigley sec 10-2).

    Parameters
    ----------
    force : float or array_like
        Spring force F [N].
    mean_diameter : float or array_like
        Mean coil diameter D [m].
    wire_diameter : float or array_like
        Wire diameter d [m].

    Returns
    -------
    float or numpy.ndarray
        Body shear stress tau [Pa].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-2.
    """
    c = mean_diameter / wire_diameter
    return wahl_factor(c) * 8.0 * force * mean_diameter / (np.pi * wire_diameter**3)


def body_coils(active_coils_count, shear_modulus, young_modulus):
    """Body coils of an extension spring with ordinary hooks, N_b = N_a - G/E [-] (Shigley sec 10-11).

    Parameters
    ----------
    active_coils_count : float or array_like
        Number of active coils N_a [-].
    shear_modulus : float or array_like
        Shear modulus G [Pa].
    young_modulus : float or array_like
        Young's modulus E [Pa].

    Returns
    -------
    float or numpy.ndarray
        Number of body coils N_b [-].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-11.
    """
    return active_coils_count - shear_modulus / young_modulus


def body_length(wire_diameter, body_coils_count):
    """Close-wound body length L_b = d (N_b + 1) [m] (Shigley sec 10-11).

    Parameters
    ----------
    wire_diameter : float or array_like
        Wire diameter d [m].
    body_coils_count : float or array_like
        Number of body coils N_b [-].

    Returns
    -------
    float or numpy.ndarray
        Body length L_b [m].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-11.
    """
    return wire_diameter * (body_coils_count + 1.0)


def free_length_full_loops(wire_diameter, mean_diameter, body_coils_count):
    """Free length inside two full-loop hooks L_0 = 2 (D - d) + (N_b + 1) d [m] (Shigley sec 10-11).

    Parameters
    ----------
    wire_diameter : float or array_like
        Wire diameter d [m].
    mean_diameter : float or array_like
        Mean coil diameter D [m].
    body_coils_count : float or array_like
        Number of body coils N_b [-].

    Returns
    -------
    float or numpy.ndarray
        Free length L_0 inside the loops [m].

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., sec 10-11.
    """
    return 2.0 * (mean_diameter - wire_diameter) + body_length(wire_diameter, body_coils_count)


@dataclass
class ExtensionSpringSizing:
    """The sized spring [SI]; ``stress_ok`` False means no candidate wire met the allowable stress.

    Parameters
    ----------
    material : str
        Key of the wire material.
    stiffness_N_per_m : float
        Spring rate K the spring is sized for [N/m].
    peak_force_N : float
        Peak spring force F [N].
    spring_index : float
        Spring index C = D / d [-].
    allowable_fraction : float
        Allowable body shear stress as a fraction f of S_ut [-].
    wire_diameter_m : float
        Chosen wire diameter d [m].
    mean_coil_diameter_m : float
        Mean coil diameter D = C d [m].
    outer_coil_diameter_m : float
        Outer coil diameter D + d [m].
    active_coils : float
        Active coils N_a [-].
    body_coils : float
        Body coils N_b [-].
    body_length_m : float
        Close-wound body length L_b [m].
    free_length_full_loops_m : float
        Free length inside two full-loop hooks L_0 [m].
    shear_modulus_Pa : float
        Shear modulus G of the wire [Pa].
    young_modulus_Pa : float
        Young's modulus E of the wire [Pa].
    wahl_factor : float
        Wahl factor K_W [-].
    shear_stress_Pa : float
        Peak body shear stress tau [Pa].
    tensile_strength_Pa : float
        Minimum tensile strength S_ut of the wire [Pa].
    allowable_shear_stress_Pa : float
        Allowable body shear stress f S_ut [Pa].
    hook_bending_stress_Pa : float
        Hook bending stress sigma_A [Pa].
    allowable_hook_bending_stress_Pa : float
        Allowable hook bending stress [Pa] (Table 10-7 end bending fraction of S_ut).
    hook_torsion_stress_Pa : float
        Hook torsion stress tau_B [Pa].
    allowable_hook_torsion_stress_Pa : float
        Allowable hook torsion stress [Pa] (Table 10-7 end torsion fraction of S_ut).
    stress_ok : bool
        True when body and hook stresses are within their allowables.
    candidates_tried : int
        Number of wire diameters tried.
    steps : list of CalcStep, optional
        Calculation-sheet entries.
    shortfall : str, optional
        Why no wire qualifies (empty when ``stress_ok``), e.g. "no preferred wire up to 6.5 mm meets the body and
        hook stresses".
    """

    material: str
    stiffness_N_per_m: float
    peak_force_N: float
    spring_index: float
    allowable_fraction: float
    wire_diameter_m: float
    mean_coil_diameter_m: float
    outer_coil_diameter_m: float
    active_coils: float
    body_coils: float
    body_length_m: float
    free_length_full_loops_m: float
    shear_modulus_Pa: float
    young_modulus_Pa: float
    wahl_factor: float
    shear_stress_Pa: float
    tensile_strength_Pa: float
    allowable_shear_stress_Pa: float
    hook_bending_stress_Pa: float
    allowable_hook_bending_stress_Pa: float
    hook_torsion_stress_Pa: float
    allowable_hook_torsion_stress_Pa: float
    stress_ok: bool
    candidates_tried: int
    steps: list[CalcStep] = field(default_factory=list)
    shortfall: str = ""

    @property
    def stress_ratio(self) -> float:
        """allowable / actual shear stress [-] (>= 1 passes)."""
        return self.allowable_shear_stress_Pa / self.shear_stress_Pa

    def to_summary(self) -> dict:
        """JSON-able summary, SI, unit-suffixed keys.

        Returns
        -------
        dict
            Key (e.g. ``wire_diameter_m``) -> value, without the calculation steps.
        """
        return {
            "material": self.material,
            "stiffness_N_per_m": self.stiffness_N_per_m,
            "peak_force_N": self.peak_force_N,
            "spring_index": self.spring_index,
            "allowable_fraction": self.allowable_fraction,
            "wire_diameter_m": self.wire_diameter_m,
            "mean_coil_diameter_m": self.mean_coil_diameter_m,
            "outer_coil_diameter_m": self.outer_coil_diameter_m,
            "active_coils": self.active_coils,
            "body_coils": self.body_coils,
            "body_length_m": self.body_length_m,
            "free_length_full_loops_m": self.free_length_full_loops_m,
            "shear_modulus_Pa": self.shear_modulus_Pa,
            "young_modulus_Pa": self.young_modulus_Pa,
            "wahl_factor": self.wahl_factor,
            "shear_stress_Pa": self.shear_stress_Pa,
            "tensile_strength_Pa": self.tensile_strength_Pa,
            "allowable_shear_stress_Pa": self.allowable_shear_stress_Pa,
            "hook_bending_stress_Pa": self.hook_bending_stress_Pa,
            "allowable_hook_bending_stress_Pa": self.allowable_hook_bending_stress_Pa,
            "hook_torsion_stress_Pa": self.hook_torsion_stress_Pa,
            "allowable_hook_torsion_stress_Pa": self.allowable_hook_torsion_stress_Pa,
            "stress_ok": self.stress_ok,
        }


def size_extension_spring(*, stiffness: float, peak_force: float, material: SpringWireMaterial,
                          spring_index: float, allowable_fraction: float,
                          wire_diameters: tuple[float, ...] = PREFERRED_WIRE_DIAMETERS_M) -> ExtensionSpringSizing:
    """Smallest preferred wire d (within the material's data range) with K_W 8 F D/(pi d^3) <= f S_ut(d).

    The hook stresses must be within the material's Table 10-7 end allowables too. When no wire qualifies, the
    largest one is returned with ``stress_ok`` False (a failed margin, not an exception).

    Parameters
    ----------
    stiffness : float
        Spring rate K [N/m].
    peak_force : float
        Peak spring force F [N].
    material : SpringWireMaterial
        Wire material (strength fits, moduli, allowable fractions).
    spring_index : float
        Spring index C = D / d [-].
    allowable_fraction : float
        Allowable body shear stress as a fraction f of S_ut [-].
    wire_diameters : tuple of float, optional
        Candidate wire diameters [m]; default the preferred SI sizes (Norton).

    Returns
    -------
    ExtensionSpringSizing
        The sized spring with its stresses, allowables and calculation steps.

    Raises
    ------
    ValueError
        When no candidate diameter lies in the material's strength data range.

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., secs 10-2, 10-3, 10-11 and Tables 10-4, 10-5, 10-7;
    Norton, Machine Design (preferred wire diameters).
    """
    candidates = sorted(d for d in wire_diameters if material.covers(d))
    if not candidates:
        low, high = material.diameter_range
        raise ValueError(f"no candidate wire diameter lies in the {low * 1e3:g}-{high * 1e3:g} mm range "
                         f"of {material.name}")
    k_w = float(wahl_factor(spring_index))
    chosen = candidates[-1]
    stress_ok = False
    tried = 0
    for d in candidates:
        tried += 1
        mean = spring_index * d
        strength = material.tensile_strength(d)
        if (coil_shear_stress(peak_force, mean, d) <= allowable_fraction * strength
                and hook_bending_stress(peak_force, mean, d) <= material.end_bending_fraction * strength
                and hook_torsion_stress(peak_force, mean, d) <= material.end_torsion_fraction * strength):
            chosen, stress_ok = d, True
            break

    d = chosen
    mean_d = spring_index * d
    g_mod = material.shear_modulus(d)
    e_mod = material.young_modulus(d)
    s_ut = material.tensile_strength(d)
    fit = material.strength_fit(d)
    tau = float(coil_shear_stress(peak_force, mean_d, d))
    tau_allow = allowable_fraction * s_ut
    sigma_a = float(hook_bending_stress(peak_force, mean_d, d))
    sigma_a_allow = material.end_bending_fraction * s_ut
    tau_b = float(hook_torsion_stress(peak_force, mean_d, d))
    tau_b_allow = material.end_torsion_fraction * s_ut
    k_a = float(hook_bending_factor(spring_index))
    k_b = float(hook_torsion_factor(HOOK_BEND_INDEX))
    n_a = float(active_coils(g_mod, d, mean_d, stiffness))
    n_b = float(body_coils(n_a, g_mod, e_mod))
    l_b = float(body_length(d, n_b))
    l_0 = float(free_length_full_loops(d, mean_d, n_b))

    shortfall = "" if stress_ok else (f"no preferred wire up to {candidates[-1] * 1e3:g} mm meets the body and "
                                      f"hook stresses")
    note = f"{shortfall}; the largest is shown" if shortfall else ""
    if allowable_fraction > material.body_torsion_fraction:
        note = (note + "; " if note else "") + (
            f"allowable fraction {allowable_fraction:g} exceeds Shigley Table 10-7's "
            f"{material.body_torsion_fraction:g} for {material.name}")
    steps = [
        CalcStep("Wahl factor", "K_W = (4C - 1)/(4C - 4) + 0.615/C", "Shigley sec 10-2",
                 {"C": (spring_index, "1")}, ("K_W", k_w, "1")),
        CalcStep("Spring wire diameter (smallest preferred size within the body and hook stresses)",
                 "smallest d with K_W 8 F (C d) / (pi d^3) <= f A / d^m (and sigma_A, tau_B below)",
                 "Shigley Tables 10-4, 10-7",
                 {"F": (peak_force, "N"), "C": (spring_index, "1"), "f": (allowable_fraction, "1"),
                  "A": (fit.coefficient_A_MPa_mm_m, "MPa*mm^m"), "m": (fit.exponent_m, "1")},
                 ("d", d, "m"), note=note, extra={"material": material.name}),
        CalcStep("Mean coil diameter", "D = C d", "Shigley sec 10-2",
                 {"C": (spring_index, "1"), "d": (d, "m")}, ("D", mean_d, "m")),
        CalcStep("Minimum tensile strength of the wire", "S_ut = A / d^m (d in mm, S_ut in MPa)",
                 "Shigley sec 10-4, Table 10-4",
                 {"A": (fit.coefficient_A_MPa_mm_m, "MPa*mm^m"), "m": (fit.exponent_m, "1"), "d": (d, "m")},
                 ("S_ut", s_ut, "Pa")),
        CalcStep("Peak body shear stress", "tau = K_W 8 F D / (pi d^3)", "Shigley sec 10-2 (Wahl factor)",
                 {"K_W": (k_w, "1"), "F": (peak_force, "N"), "D": (mean_d, "m"), "d": (d, "m")},
                 ("tau", tau, "Pa")),
        CalcStep("Allowable body shear stress", "tau_allow = f S_ut", "Shigley Table 10-7",
                 {"f": (allowable_fraction, "1"), "S_ut": (s_ut, "Pa")}, ("tau_allow", tau_allow, "Pa")),
        CalcStep("Hook bending stress at A (full loop, C1 = C)",
                 "sigma_A = F [K_A 16 D / (pi d^3) + 4 / (pi d^2)], K_A = (4 C1^2 - C1 - 1) / (4 C1 (C1 - 1))",
                 "Shigley sec 10-11 (hook point A)",
                 {"F": (peak_force, "N"), "C1": (spring_index, "1"), "K_A": (k_a, "1"), "D": (mean_d, "m"),
                  "d": (d, "m")}, ("sigma_A", sigma_a, "Pa"),
                 note=f"allowable {material.end_bending_fraction:g} S_ut = {sigma_a_allow:.4g} Pa (Table 10-7, end "
                      f"bending)"),
        CalcStep("Hook torsion stress at B (bend index C2 = 4)",
                 "tau_B = K_B 8 F D / (pi d^3), K_B = (4 C2 - 1) / (4 C2 - 4)", "Shigley sec 10-11 (hook point B)",
                 {"F": (peak_force, "N"), "C2": (HOOK_BEND_INDEX, "1"), "K_B": (k_b, "1"), "D": (mean_d, "m"),
                  "d": (d, "m")}, ("tau_B", tau_b, "Pa"),
                 note=f"allowable {material.end_torsion_fraction:g} S_ut = {tau_b_allow:.4g} Pa (Table 10-7, end "
                      f"torsion); C2 = 4 is the tightest bend Shigley recommends"),
        CalcStep("Active coils for the rate", "N_a = G d^4 / (8 D^3 K)", "Shigley sec 10-3",
                 {"G": (g_mod, "Pa"), "d": (d, "m"), "D": (mean_d, "m"), "K": (stiffness, "N/m")},
                 ("N_a", n_a, "1")),
        CalcStep("Body coils (ordinary hooks)", "N_b = N_a - G / E", "Shigley sec 10-11",
                 {"N_a": (n_a, "1"), "G": (g_mod, "Pa"), "E": (e_mod, "Pa")}, ("N_b", n_b, "1")),
        CalcStep("Free length inside full-loop hooks", "L_0 = 2 (D - d) + d (N_b + 1)", "Shigley sec 10-11",
                 {"D": (mean_d, "m"), "d": (d, "m"), "N_b": (n_b, "1")}, ("L_0", l_0, "m"),
                 note=f"close-wound body L_b = {l_b:.5g} m"),
    ]
    return ExtensionSpringSizing(
        material=material.key,
        stiffness_N_per_m=float(stiffness),
        peak_force_N=float(peak_force),
        spring_index=float(spring_index),
        allowable_fraction=float(allowable_fraction),
        wire_diameter_m=d,
        mean_coil_diameter_m=mean_d,
        outer_coil_diameter_m=mean_d + d,
        active_coils=n_a,
        body_coils=n_b,
        body_length_m=l_b,
        free_length_full_loops_m=l_0,
        shear_modulus_Pa=g_mod,
        young_modulus_Pa=e_mod,
        wahl_factor=k_w,
        shear_stress_Pa=tau,
        tensile_strength_Pa=s_ut,
        allowable_shear_stress_Pa=tau_allow,
        hook_bending_stress_Pa=sigma_a,
        allowable_hook_bending_stress_Pa=sigma_a_allow,
        hook_torsion_stress_Pa=tau_b,
        allowable_hook_torsion_stress_Pa=tau_b_allow,
        stress_ok=stress_ok,
        candidates_tried=tried,
        steps=steps,
        shortfall=shortfall,
    )


def size_extension_springs(*, stiffness, peak_force, material: SpringWireMaterial, spring_index, allowable_fraction,
                           wire_diameters: tuple[float, ...] = PREFERRED_WIRE_DIAMETERS_M
                           ) -> list[ExtensionSpringSizing]:
    """:func:`size_extension_spring` for N design points of one wire material (the batched spring sizing).

    The wire choice, the smallest candidate within the body and hook allowables, is made for all points at once
    on a (points x candidate wires) grid of stresses; each point's sizing is then completed by
    :func:`size_extension_spring` on its chosen wire, so every field and calculation step is the scalar path's.

    Parameters
    ----------
    stiffness : array_like
        Spring rate K of each point [N/m].
    peak_force : array_like
        Peak spring force F of each point [N].
    material : SpringWireMaterial
        Wire material (strength fits, moduli, allowable fractions) of all points.
    spring_index : float or array_like
        Spring index C = D / d [-].
    allowable_fraction : float or array_like
        Allowable body shear stress as a fraction f of S_ut [-].
    wire_diameters : tuple of float, optional
        Candidate wire diameters [m]; default the preferred SI sizes (Norton).

    Returns
    -------
    list of ExtensionSpringSizing
        One per point, equal to :func:`size_extension_spring` on that point's inputs.

    Raises
    ------
    ValueError
        When no candidate diameter lies in the material's strength data range.

    References
    ----------
    Shigley's Mechanical Engineering Design, 9th ed., secs 10-2, 10-3, 10-11 and Tables 10-4, 10-5, 10-7.
    """
    candidates = sorted(d for d in wire_diameters if material.covers(d))
    if not candidates:
        low, high = material.diameter_range
        raise ValueError(f"no candidate wire diameter lies in the {low * 1e3:g}-{high * 1e3:g} mm range "
                         f"of {material.name}")
    k, force, index, fraction = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float)) for v in (
        stiffness, peak_force, spring_index, allowable_fraction)))
    wire = np.asarray(candidates, dtype=float)[None, :]
    strength = np.asarray([material.tensile_strength(d) for d in candidates], dtype=float)[None, :]
    mean = index[:, None] * wire
    load = force[:, None]
    meets = ((coil_shear_stress(load, mean, wire) <= fraction[:, None] * strength)
             & (hook_bending_stress(load, mean, wire) <= material.end_bending_fraction * strength)
             & (hook_torsion_stress(load, mean, wire) <= material.end_torsion_fraction * strength))
    first = np.argmax(meets, axis=1)
    sized = []
    for j in range(k.size):
        inputs = {"stiffness": float(k[j]), "peak_force": float(force[j]), "material": material,
                  "spring_index": float(index[j]), "allowable_fraction": float(fraction[j])}
        if meets[j, first[j]]:
            one = size_extension_spring(**inputs, wire_diameters=(candidates[first[j]],))
            sized.append(dataclasses.replace(one, candidates_tried=int(first[j]) + 1))
        else:  # no wire qualifies: the scalar path reports the largest with its shortfall
            sized.append(size_extension_spring(**inputs, wire_diameters=tuple(candidates)))
    return sized
