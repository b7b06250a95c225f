"""hasctl.errors: the shared checks of TOML values (tables, referenced files)."""

from __future__ import annotations

import pytest

from hasctl.controllers.strategies import design_from_dict
from hasctl.errors import ParameterError, check_file
from hasctl.simulation.excitation import excitation_from_dict


def test_check_file_resolves_relative_to_the_toml_folder(tmp_path):
    (tmp_path / "m.npz").write_bytes(b"")
    assert check_file("m.npz", tmp_path, "controllers.sha.ss", "a file name",
                      "an .npz file") == tmp_path / "m.npz"
    with pytest.raises(ParameterError, match=r"^controllers.sha.ss = 3 must be a file name$"):
        check_file(3, tmp_path, "controllers.sha.ss", "a file name", "an .npz file")
    with pytest.raises(ParameterError, match=r"controllers.sha.ss: file .*nope.npz' not found; "
                                             r"allowed: an .npz file"):
        check_file("nope.npz", tmp_path, "controllers.sha.ss", "a file name", "an .npz file")


@pytest.mark.parametrize("data, message", [
    ([1], r"s.toml: \[design\] must be a table, not list"),
    ({"nmae": "x"}, r"unknown key design.nmae \(did you mean 'name'"),
    ({"options": 3}, r"\[design.options\] must be a table, not int"),
    ({"options": {"valve_lw": "linear"}}, r"unknown key design.options.valve_lw \(did you mean"),
])
def test_design_table_errors_name_the_key(data, message):
    with pytest.raises(ParameterError, match=message):
        design_from_dict(data, "s.toml")


def test_signal_table_errors_name_the_source():
    with pytest.raises(ParameterError, match=r"^sc.toml: unknown key injection.signal.kindd \("
                                             r"did you mean 'kind'"):
        excitation_from_dict({"kindd": "prbs"}, "sc.toml")
    with pytest.raises(ParameterError, match=r"\[injection.signal\] must be a table, not str"):
        excitation_from_dict("prbs", "sc.toml")
