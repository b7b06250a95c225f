"""Every number of the README's results table is a key of reports/results.json.

Each row names its keys; each cell's numbers are compared with the values at the
precision the README prints them (half a unit of the last printed digit). A row without
keys fails the test: a README figure that no report file holds cannot be checked.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
STRATEGIES = ("pid", "classical", "intelligent")


def _td(scenario, metric, scale=1.0):
    return lambda d, s: d["time_domain"][scenario][s][metric] * scale


def _rob(quantity):
    return lambda d, s: d["robustness"][s]["ema"][quantity]


# row label -> the keys of its numbers, in the order they appear in each cell
ROWS = {
    "step: initial force fight peak": [_td("step", "initial_force_fight_peak_kN")],
    "step: load-induced surface deviation": [_td("step", "load_induced_deviation_mrad")],
    "step: load-induced force fight peak": [_td("step", "load_induced_force_fight_peak_kN")],
    "step: tracking error RMS before the load": [
        _td("step", "tracking_error_rms_before_load_mrad")],
    "dynamic (1 Hz sine): tracking error RMS before the load": [
        _td("dynamic", "tracking_error_rms_before_load_mrad")],
    "dynamic: pre-load force fight peak (at the sine's start, t = 0.01 s)": [
        _td("dynamic", "initial_force_fight_peak_kN")],
    "dynamic: force fight RMS": [_td("dynamic", "force_fight_rms_kN")],
    "step: peak commanded valve current / motor voltage / motor current": {
        # pid's cell also gives the time at the valve-current and motor-current limits [ms]
        "pid": [_td("step", "effort_sha_max_A"), None, _td("step", "time_at_limit_isv_s", 1e3),
                _td("step", "effort_ema_max_V"), _td("step", "motor_current_max_A"),
                _td("step", "time_at_limit_im_s", 1e3)],
        "other": [_td("step", "effort_sha_max_A"), _td("step", "effort_ema_max_V"),
                  _td("step", "motor_current_max_A")]},
    "worst-case EMA loop margins over every reachable frozen gain set (discrete-time loop)": {
        "pid": [_rob("gain_margin_db"), _rob("phase_margin_deg")],
        "classical": [_rob("gain_margin_db"), _rob("phase_margin_deg")],
        "intelligent": [_rob("gain_margin_db"), _rob("phase_margin_deg"),
                        lambda d, s: d["robustness"][s]["n_gain_sets"]]},
}
NUMBER = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?)(?![\w.])")


def _table():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text.split("## Results", 1)[1].split("\n\n", 2)[1]
    rows = {}
    for line in block.splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return rows


def test_every_row_has_keys():
    assert set(_table()) == set(ROWS)


@pytest.mark.parametrize("label", list(ROWS))
def test_row_matches_results_json(label):
    d = json.loads((ROOT / "reports" / "results.json").read_text(encoding="utf-8"))
    cells = _table()[label]
    keys = ROWS[label]
    for s, cell in zip(STRATEGIES, cells, strict=True):
        ks = keys if isinstance(keys, list) else keys.get(s, keys.get("other"))
        shown = NUMBER.findall(cell)
        assert len(shown) == len(ks), (label, s, cell)
        for text, key in zip(shown, ks, strict=True):
            if key is None:          # a limit quoted from Table 5 (0.2 A), not a result
                continue
            value = key(d, s)
            decimals = len(text.split(".")[1]) if "." in text else 0
            # the README rounds to the digits it prints: half a unit of the last one
            assert abs(value - float(text)) <= 0.5 * 10.0 ** -decimals + 1e-12, \
                (label, s, text, value)
