"""Modelling options of the plant (valve law, efficiency placement, limits).

A light module (no python-control, no numba) so that configuration, the
command line and the packed layouts can use it without loading the compiled
kernels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import ParameterError, shorten, suggest

if TYPE_CHECKING:
    from ..parameters import EMAParameters

__all__ = ["PlantOptions", "VALVE_LAWS", "EFFICIENCY_PLACEMENTS"]

VALVE_LAWS = ("linear", "orifice")
EFFICIENCY_PLACEMENTS = ("paper", "physical")


@dataclass(frozen=True)
class PlantOptions:
    """Modelling options of the plant.

    Attributes
    ----------
    valve_law : {"linear", "orifice"}
        ``"linear"``: paper Eq. 9, ``Q = k_sq x_sv - k_sc p_f`` [m^3/s] (default).
        ``"orifice"``: turbulent orifice flow with supply and return pressure,
        calibrated so that its linearisation at null equals k_sq; k_sc is kept
        as leakage (docs/model.md, section 'SHA').
    efficiency : {"paper", "physical"}
        Where the EMA transmission efficiency eta enters. ``"paper"`` (Eq. 15,
        default): ``omega_m = eta k_gm x_m'`` and ``T_L = F_m/(eta k_gm)``.
        ``"physical"``: ``omega_m = k_gm x_m'`` and ``T_L = F_m/(eta k_gm)``
        (losses only in the force path, motoring quadrant).
    limits : bool
        Enable the saturation elements: valve current, spool stroke, motor
        voltage, motor current (values in the parameter set). Default True.
    """

    valve_law: str = "linear"
    efficiency: str = "paper"
    limits: bool = True

    def __post_init__(self):
        if self.valve_law not in VALVE_LAWS:
            raise ParameterError(
                "options.valve_law = "
                f"{shorten(self.valve_law)}{suggest(str(self.valve_law), VALVE_LAWS)}"
                f" is not allowed; allowed: {', '.join(VALVE_LAWS)}")
        if self.efficiency not in EFFICIENCY_PLACEMENTS:
            raise ParameterError(
                f"options.efficiency = {shorten(self.efficiency)}"
                f"{suggest(str(self.efficiency), EFFICIENCY_PLACEMENTS)} is not allowed; "
                f"allowed: {', '.join(EFFICIENCY_PLACEMENTS)}")
        if not isinstance(self.limits, bool):
            raise ParameterError(f"options.limits = {shorten(self.limits)} must be true or false")

    def ema_ratios(self, ema: EMAParameters) -> tuple[float, float]:
        """Return ``(N_kin, N_force)`` [rad/m] for these options and EMA parameters.

        ``omega_m = N_kin dx_m/dt`` and ``T_L = F_m / N_force`` (Eq. 15 and
        docs/model.md, section 'EMA').
        """
        n = ema.efficiency * ema.transmission_ratio
        if self.efficiency == "paper":
            return n, n
        return ema.transmission_ratio, n

    def ema_inertia(self, ema: EMAParameters) -> float:
        """``j_m N_kin`` [kg m^2 rad/m]: the motor-side inertia term of Eq. 13-15.

        The EMA's reflected mass at the screw is ``j_m N_kin N_force`` [kg]; the
        equations are written per unit ``N_force`` (torque balance), so the code
        carries ``j_m N_kin``.
        """
        n_kin, _ = self.ema_ratios(ema)
        return ema.rotor_inertia * n_kin

    def to_dict(self) -> dict:
        """JSON/TOML-ready dict of the three options."""
        return {"valve_law": self.valve_law, "efficiency": self.efficiency,
                "limits": self.limits}
