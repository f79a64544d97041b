"""The unit-facts cache: the same SI values as pint itself, a damaged file ignored, pint not imported when warm."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import inpipe_design.config.units as units

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = [("103 mm", "length"), ("4.5 in", "length"), ("413 kPa", "pressure"), ("15 degC", "temperature"),
           ("15 A*h", "charge"), ("42 kN/m", "stiffness"), ("0.007 deg/s/Hz**0.5", "noise_density_rate"),
           ("180e-6 g0/Hz**0.5", "noise_density_accel"), ("2.0e-5 kg*m^2", "inertia"),
           ("9.5 mN*m/A", "torque_constant"),
           ("20 deg", "angle"), ("3 Hz", "angular_speed"), ("100 rad/s", "frequency"), ("45 %", "dimensionless"),
           ("60 rpm", "angular_speed"), ("0.5 rad/s**2", "angular_acceleration"), ("32 degF", "temperature")]


def _fresh(monkeypatch, tmp_path):
    monkeypatch.setenv("INPIPE_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(units, "_FACTS", {})
    monkeypatch.setattr(units, "_KIND_DIMENSIONS", {})
    monkeypatch.setattr(units, "_FACTS_LOADED", False)


def _pint_si(text: str, kind: str) -> float:
    """The value straight from pint (the reference), with the module's angle conventions applied by hand."""
    reg = units.registry()
    number, unit_text = units._split_quantity(text)
    quantity = reg.Quantity(number, reg.parse_units(units._UnitGrammar(unit_text).parse()))
    magnitude = float(quantity.to_base_units().magnitude)
    if kind == "angular_speed" and "Hz" in text:
        magnitude *= 2 * 3.141592653589793
    if kind == "frequency" and "rad" in text:
        magnitude /= 2 * 3.141592653589793
    return float(f"{magnitude:.12g}")


@pytest.mark.parametrize("text, kind", SAMPLES)
def test_cached_facts_give_pints_values(monkeypatch, tmp_path, text, kind):
    _fresh(monkeypatch, tmp_path)
    cold = units.parse_quantity(text, kind)
    _fresh(monkeypatch, tmp_path)  # memory cleared: the file answers now
    warm = units.parse_quantity(text, kind)
    assert cold == warm
    assert warm == pytest.approx(_pint_si(text, kind), rel=1e-11)


def test_every_unit_of_the_bundled_files_round_trips(monkeypatch, tmp_path):
    texts = set()
    for path in list((ROOT / "configs").rglob("*.yaml")) + list((ROOT / "inpipe_design" / "data").rglob("*.yaml")):
        texts |= set(re.findall(r'"(-?[0-9][0-9.e+-]*\s+[A-Za-z][^"]*)"', path.read_text(encoding="utf-8")))
    assert len(texts) > 50
    _fresh(monkeypatch, tmp_path)
    cold = {t: units._to_quantity(t) for t in sorted(texts) if _readable(t)}
    _fresh(monkeypatch, tmp_path)
    warm = {t: units._to_quantity(t) for t in cold}
    assert warm == cold


def _readable(text: str) -> bool:
    try:
        units._to_quantity(text)
        return True
    except units.UnitParseError:
        return False


def test_a_damaged_cache_file_is_ignored(monkeypatch, tmp_path):
    _fresh(monkeypatch, tmp_path)
    expected = units.parse_quantity("103 mm", "length")
    path = units._facts_path()
    assert path.is_file()
    assert "mm" in json.loads(path.read_bytes().partition(b"\n")[2])["units"]  # a checksum line, then JSON
    path.write_text("{ broken json")
    _fresh(monkeypatch, tmp_path)
    assert units.parse_quantity("103 mm", "length") == expected


def test_a_warm_config_load_does_not_import_pint(tmp_path):
    env = {"INPIPE_CACHE_DIR": str(tmp_path), "PATH": ""}
    code = "import sys; from inpipe_design.config import load_config; load_config(); print('pint' in sys.modules)"
    subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True)  # fills the cache
    warm = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
    assert warm.stdout.strip() == "False"
