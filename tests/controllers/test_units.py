"""Gain units have one home (hasctl.controllers.gains.gain_unit): the kernel's output
units and the gain ranges read it; checked against the units written out by hand."""

from __future__ import annotations

from hasctl.controllers.gains import gain_unit
from hasctl.controllers.kernels.layout import OUTPUT_NAMES, OUTPUT_UNITS
from hasctl.controllers.ranges import _FIELDS


def test_gain_unit_by_hand():
    assert [gain_unit("sha", t) for t in ("kp", "ki", "kd", "omega_d")] == [
        "A/m", "A/(m*s)", "A*s/m", "rad/s"]
    assert [gain_unit("ema", t, "N") for t in ("kp", "ki", "kd")] == [
        "V/N", "V/(N*s)", "V*s/N"]


def test_kernel_output_units_are_the_gain_units():
    units = dict(zip(OUTPUT_NAMES, OUTPUT_UNITS, strict=True))
    assert units["Kp_sha"] == "A/m" and units["Ki_ema"] == "V/(m*s)"
    assert units["Kd_fsha"] == "A*s/N" and units["Kp_fema"] == "V/N"
    for name, unit in units.items():
        if name[:2] in ("Kp", "Ki", "Kd"):
            term, loop = name[:2].lower(), name[3:]
            actuator = loop.removeprefix("f")
            assert unit == gain_unit(actuator, term, "N" if loop.startswith("f") else "m")


def test_range_fields_are_the_gain_units():
    assert _FIELDS == {"sha_kp": "A/m", "sha_ki": "A/(m*s)", "sha_kd": "A*s/m",
                       "ema_kp": "V/m", "ema_ki": "V/(m*s)", "ema_kd": "V*s/m"}
