"""One spelling of a parameter path (``sha.bulk_modulus``) and one conversion to the
keyword of HASParameters.replace (``sha__bulk_modulus``)."""

from __future__ import annotations

import pytest

from hasctl.errors import ParameterError
from hasctl.montecarlo.uncertainty import parameter_names
from hasctl.parameters import TABLE5, parameter_keyword, split_parameter_path


def test_split_and_keyword():
    assert split_parameter_path("sha.bulk_modulus") == ("sha", "bulk_modulus")
    assert split_parameter_path("sha__bulk_modulus") == ("sha", "bulk_modulus")
    assert parameter_keyword("surface.inertia") == "surface__inertia"
    assert parameter_keyword("surface__inertia") == "surface__inertia"
    for bad in ("bulk_modulus", "sha.", ".x", ""):
        with pytest.raises(ParameterError, match="section.field"):
            split_parameter_path(bad)


def test_value_and_replace_through_the_keyword():
    assert TABLE5.value("sha.bulk_modulus") == 8e8          # Table 5 [Pa]
    p = TABLE5.replace(**{parameter_keyword("sha.bulk_modulus"): 6e8})
    assert p.sha.bulk_modulus == 6e8 and p.value("sha.bulk_modulus") == 6e8


def test_every_monte_carlo_name_round_trips():
    for name in parameter_names():
        section, field = split_parameter_path(name)
        assert getattr(getattr(TABLE5, section), field) == TABLE5.value(name)
        assert parameter_keyword(name) == f"{section}__{field}"
