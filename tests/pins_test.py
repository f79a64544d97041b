"""Anchor pins (the paper's 0.2 in x 0.9 in AISI 416; the bundled design's 1/4 in) in shear and bending, by hand."""

from __future__ import annotations

import math

import pytest

from inpipe_design.calc.materials import PIN_MATERIALS, pin_material
from inpipe_design.calc.pins import check_pin, pin_bending_moment, pin_bending_stress, pin_shear_stress
from inpipe_design.pipeline.design import run_until

INCH = 0.0254
KSI = 4.4482216152605 / INCH**2 * 1e3


def test_pin_stresses_by_hand():
    """F = 1000 N on a 0.2 in x 0.9 in pin: area 20.27 mm^2, tau = 24.67 MPa; M = 5.715 N m, sigma = 443.9 MPa."""
    d, length, force = 0.2 * INCH, 0.9 * INCH, 1000.0
    area = math.pi * d**2 / 4
    assert area == pytest.approx(20.268e-6, rel=1e-4)
    assert pin_shear_stress(force, d) == pytest.approx(force / (2 * area), rel=1e-12)
    assert pin_shear_stress(force, d) == pytest.approx(24.67e6, rel=1e-3)
    assert pin_shear_stress(force, d, shear_planes=1) == pytest.approx(2 * 24.67e6, rel=1e-3)
    assert pin_bending_moment(force, length) == pytest.approx(5.715, rel=1e-12)
    # Beam formula sigma = M c / I with I = pi d^4 / 64, c = d / 2: an independent form of 32 M / (pi d^3).
    moment = force * length / 4
    second_moment = math.pi * d**4 / 64
    assert pin_bending_stress(moment, d) == pytest.approx(moment * (d / 2) / second_moment, rel=1e-12)
    assert pin_bending_stress(moment, d) == pytest.approx(443.9e6, rel=1e-3)


def test_check_pin_uses_von_mises_shear_yield():
    material = pin_material("aisi_416_annealed")
    check = check_pin(force=1000.0, diameter=0.2 * INCH, length=0.9 * INCH, material=material)
    assert check.shear_planes == 2
    assert check.shear_yield_strength_Pa == pytest.approx(0.577 * material.yield_strength, rel=1e-3)
    assert check.yield_strength_Pa == pytest.approx(40 * KSI, rel=2e-3)  # 40 ksi annealed yield


def test_pin_materials_carry_sources():
    assert PIN_MATERIALS["aisi_416_hardened"].yield_strength == pytest.approx(85 * KSI, rel=2e-3)
    for material in PIN_MATERIALS.values():
        assert material.source


def _run_spring(config):
    return run_until(config, "spring")["spring"]


def test_paper_pins_pass_hardened_and_fail_annealed(paper_config, tmp_cache):
    """The bundled 1/4 in pin (issue 18; the paper's is 0.2 in) under the 60 kN/m spring's peak force.

    By hand: F = K (s(H_min) - s0) = 60 kN/m x (138.53 - 115) mm = 1412 N (s = sqrt(a^2 + t^2 + 2 a t cos(beta)) at
    4.5 in, beta = 10.79 deg); sigma = 32 (F L / 4) / (pi d^3) = 321 MPa: above annealed 416's 40 ksi (276 MPa)
    yield, below the hardened 85 ksi (586 MPa).
    """
    assert paper_config.pins.diameter == pytest.approx(0.25 * INCH)
    hardened = _run_spring(paper_config)
    by_name = {m.name: m for m in hardened.margins}
    force = hardened.summary["peak_spring_force_N"]
    a, t, beta = 0.103, 0.036, math.asin((4.5 * INCH - 0.05 - 0.025) / 0.21)
    assert force == pytest.approx(60e3 * (math.sqrt(a * a + t * t + 2 * a * t * math.cos(beta)) - 0.115), rel=1e-9)
    sigma = 32 * (force * 0.9 * INCH / 4) / (math.pi * (0.25 * INCH) ** 3)
    assert sigma == pytest.approx(321e6, rel=2e-3) and 40 * KSI < sigma < 85 * KSI
    assert by_name["spring.pins.bending_stress"].value == pytest.approx(sigma, rel=1e-12)
    assert by_name["spring.pins.bending_stress"].passed
    assert by_name["spring.pins.shear_stress"].passed

    paper_config.pins.material = "aisi_416_annealed"
    annealed = {m.name: m for m in _run_spring(paper_config).margins}
    assert not annealed["spring.pins.bending_stress"].passed
    assert annealed["spring.pins.shear_stress"].passed


def test_design_without_pins_has_no_pin_margins(paper_config, tmp_cache):
    paper_config.pins = None
    result = _run_spring(paper_config)
    assert not [m for m in result.margins if m.name.startswith("spring.pins")]
    assert "pins" not in result.summary
