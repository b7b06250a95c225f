"""Summary of a parameter set and its linear model (``hasctl model``, the report)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .linear import linear_model
from .modes import modes
from .options import PlantOptions
from .tf import tf_coefficients

if TYPE_CHECKING:
    from ..parameters import HASParameters

__all__ = ["model_summary"]


def _tf_dict(tf, inp, out, unit):
    num, den = tf
    return {"num": [float(c) for c in num], "den": [float(c) for c in den],
            "input": inp, "output": out, "units": unit,
            "note": "coefficients of s^n ... s^0, SI units; denominator monic"}


def model_summary(params: HASParameters, options: PlantOptions | None = None) -> dict:
    """Parameter set and linear model summary as a JSON-ready ``dict`` (SI units).

    Parameters
    ----------
    params : HASParameters
        Parameter set.
    options : PlantOptions, optional
        Modelling options.

    Returns
    -------
    dict
        Keys ``parameters``, ``options``, ``open_loop_poles`` ([re, im] pairs,
        rad/s), ``modes``, ``sha_blocked_tf``, ``ema_blocked_tf``.
    """
    options = PlantOptions() if options is None else options
    A = linear_model(params, options)[0]
    poles = sorted(np.linalg.eigvals(A), key=lambda z: (abs(z), z.imag))
    mode_list = [{"natural_frequency_rad_s": m.natural_frequency,
                  "damping": None if m.damping != m.damping else m.damping,
                  "pole": [m.pole.real, m.pole.imag]} for m in modes(A)]
    return {
        "parameters": {"name": params.name, "citation": params.citation, **params.to_dict()},
        "options": options.to_dict(),
        "open_loop_poles": [[float(z.real), float(z.imag)] for z in poles],
        "modes": mode_list,
        "sha_blocked_tf": _tf_dict(_blocked(params, options, "sha"), "u_sv", "x_s", "m/A"),
        "ema_blocked_tf": _tf_dict(_blocked(params, options, "ema"), "u_m", "x_m", "m/V"),
    }


def _blocked(params, options, act):
    """(num, den) of one actuator alone on the blocked surface (Eq. 11 / Eq. 16)."""
    A, B, C, D, _s, inputs, outputs = linear_model(params, options, sha=act == "sha",
                                                   ema=act == "ema", surface="blocked")
    o = outputs.index("x_s" if act == "sha" else "x_m")
    i = inputs.index("u_sv" if act == "sha" else "u_m")
    return tf_coefficients(A, B[:, [i]], C[[o], :], D[o, i])
