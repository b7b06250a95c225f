"""The signal names of the loops a controller may command, and the inputs it may read.

Plain data shared by the LTI controllers (:mod:`hasctl.controllers.lti`), the Python
controllers (:mod:`hasctl.controllers.python_controller`) and the linear interconnections
(:mod:`hasctl.analysis.interconnect`).
"""

from __future__ import annotations

__all__ = ["INPUTS", "LOOP_SIGNALS", "FORCE_LOOP_SIGNALS", "CONTROLLER_LOOPS"]

INPUTS = ("e", "F", "v")
"""Allowed controller inputs, in this order: the loop's position error [m], the loop's own
measured actuator force [N], the loop's own measured rod velocity [m/s]."""
LOOP_SIGNALS = {"sha": {"e": "e_s", "F": "F_s", "v": "v_s", "u": "c_sv", "unit": "A"},
                "ema": {"e": "e_m", "F": "F_m", "v": "v_m", "u": "c_m", "unit": "V"}}
"""Signal names of each loop's controller in the linear interconnections
(:mod:`hasctl.analysis.interconnect`) and the unit of its command."""
FORCE_LOOP_SIGNALS = {"sha_force": {"e": "e_fs", "u": "u_11", "unit": "A",
                                    "actuator": "sha"},
                      "ema_force": {"e": "e_fm", "u": "u_21", "unit": "V",
                                    "actuator": "ema"}}
"""The force loops an LTI controller may replace the PID of: the name of its input, the force
error [N] (as :func:`hasctl.controllers.kernels.step.controller_step` defines it), of its
output and the unit of its command, and the actuator it drives."""
CONTROLLER_LOOPS = (*LOOP_SIGNALS, *FORCE_LOOP_SIGNALS)
"""Every loop an :class:`LTIController` may command: ``"sha"``, ``"ema"`` (position),
``"sha_force"``, ``"ema_force"`` (force)."""
