"""Every linear analysis of one parameter set and gain set, as one typed result.

:func:`linear_study` computes what the frequency-response report shows: the
loop-at-a-time margins with their requirement check, the open-loop plant
Bode data, the gang of four, the command response, the feed-forward benefit,
the fuzzy gain envelope and the parameter sensitivity. It writes nothing;
:mod:`hasctl.report.frequency` renders a :class:`LinearStudy`.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

from ..controllers.gains import GainSet
from ..controllers.ranges import GainRanges
from ..controllers.tuned import DEFAULT_GAINS
from ..parameters import TABLE5, HASParameters
from ..plant import Plant
from .closedloop import CommandResponse, command_response, gang_of_four
from .envelope import GainEnvelope, gain_envelope
from .feedforward_benefit import FeedforwardAnalysis, feedforward_analysis
from .frequency import PlantBode, plant_bode
from .margin_sensitivity import SensitivityResult, parameter_sensitivity
from .requirements import DEFAULT_REQUIREMENTS, Requirements
from .stability import LoopAnalysis, loop_analysis

if TYPE_CHECKING:
    from collections.abc import Callable

    from ..controllers.strategies import Strategy
    from .frozen import Robustness

__all__ = ["LinearStudy", "linear_study", "RESULT_KEYS"]

RESULT_KEYS = ("gain_margin_db", "phase_margin_deg", "gain_crossover_rad_s",
               "phase_crossover_rad_s", "delay_margin_s", "sensitivity_peak",
               "kp", "ki", "kd", "omega_d")
"""Keys guaranteed in ``results["loops"]["sha"|"ema"]`` (units in docs/frequency_response.md)."""


@dataclasses.dataclass(frozen=True, eq=False)
class LinearStudy:
    """The linear analyses of one parameter set and gain set (:func:`linear_study`).

    Attributes
    ----------
    params : HASParameters
        Plant parameters.
    gains : GainSet
        PID gains analysed.
    requirements : Requirements
        Margin requirement (GM [dB], PM [deg]).
    quick : bool
        Coarse grids.
    plant : Plant
        The linear plant.
    loops : LoopAnalysis
        Loop-at-a-time margins and requirement checks.
    bode : PlantBode
        Open-loop plant frequency responses.
    gang_of_four : dict of str to GangOfFour
        Per loop (``"sha"``, ``"ema"``).
    command : CommandResponse
        theta_ref -> theta_c and F_fight with both loops closed.
    feedforward : FeedforwardAnalysis
        Benefit of the feed-forward, nominal and perturbed plant.
    envelope : GainEnvelope
        Frozen-gain envelope of the scheduled ranges that are compared (default the
        stored intelligent strategy's, :func:`hasctl.controllers.tuned.tuned_intelligent`).
    ranges_source : str
        Where the envelope's ranges come from (printed by the report).
    robustness : Robustness
        Worst-case margins of the compared strategy over every frozen gain set it can
        reach, force loops included (:func:`hasctl.analysis.frozen.robustness`: GM [dB],
        PM [deg], Ms [-]).
    sensitivity : SensitivityResult
        One-at-a-time parameter sensitivity.
    discrete : dict
        Loop (``"sha"``, ``"ema"``) -> margins of the discrete-time loop as implemented
        at the 10 kHz loop rate (:func:`hasctl.analysis.sweep.discrete_margins`).
    validation : dict or None
        The sine-stream validation against the nonlinear loop
        (:func:`hasctl.analysis.sweep.validation_study`); None when not computed.
    broadband : dict or None
        One multisine run per pid loop, its fitted model and the fit's margins
        (:func:`hasctl.analysis.broadband.broadband_comparison`); computed with the
        validation, None without it.
    runtime_s : float
        Wall time of the computation [s].
    """

    params: HASParameters
    gains: GainSet
    requirements: Requirements
    quick: bool
    plant: Plant
    loops: LoopAnalysis
    bode: PlantBode
    gang_of_four: dict
    command: CommandResponse
    feedforward: FeedforwardAnalysis
    envelope: GainEnvelope
    ranges_source: str
    robustness: Robustness
    sensitivity: SensitivityResult
    runtime_s: float
    discrete: dict = dataclasses.field(default_factory=dict)
    validation: dict | None = None
    broadband: dict | None = None

    def to_dict(self) -> dict:
        """The content of ``results.json`` (SI units, frequencies [rad/s]) without ``meta``.

        Keys: ``loops`` (``sha``, ``ema``, ``sha_alone``, ``ema_alone``,
        ``sha_ema_freewheel``, ``ema_sha_damping`` -> margins and
        gains, :data:`RESULT_KEYS` guaranteed for ``sha`` and ``ema``),
        ``requirements``, ``closed_loop``, ``parameters``, ``gains``,
        ``gang_of_four``, ``command_response``, ``feedforward``, ``envelope``,
        ``sensitivity``; ``loops.sha|ema.discrete`` (the discrete-time loop's margins,
        the same keys) and ``validation`` (per loop, the sine-stream estimate against the
        discrete-time prediction).
        """
        out = self.loops.to_dict()
        out["parameters"] = {"name": self.params.name, **self.params.to_dict()}
        out["gains"] = self.gains.to_dict()
        out["gang_of_four"] = {k: g.to_dict() for k, g in self.gang_of_four.items()}
        out["command_response"] = self.command.to_dict()
        out["feedforward"] = self.feedforward.to_dict()
        out["envelope"] = {**self.envelope.to_dict(), "ranges_source": self.ranges_source,
                           "with_force_loops": self.robustness.to_dict()}
        out["sensitivity"] = self.sensitivity.to_dict()
        from .requirements import check_requirements
        for k, m in self.discrete.items():
            out["loops"][k]["discrete"] = {
                **m.to_dict(), "requirement": check_requirements(m, self.requirements).to_dict()}
        if self.validation is not None:
            out["validation"] = self.validation
        if self.broadband is not None:
            out["broadband"] = self.broadband
        return out


def linear_study(params: HASParameters = TABLE5, gains: GainSet = DEFAULT_GAINS,
                 quick: bool = False, requirements: Requirements = DEFAULT_REQUIREMENTS,
                 ranges: GainRanges | None = None, ranges_source: str = "",
                 compared: Strategy | None = None, validate: bool = True, workers: int = 1,
                 progress: Callable[..., Any] | bool | None = None,
                 noise_study: bool = False) -> LinearStudy:
    """Run every linear analysis of the frequency-response report.

    Parameters
    ----------
    params : HASParameters
        Plant parameters (default Table 5).
    gains : GainSet
        PID gains.
    quick : bool
        Coarser grids and fewer envelope/sensitivity points (for tests).
    requirements : Requirements
        Margin limits (default gain margin >= 6 [dB], phase margin >= 45 [deg]).
    ranges : GainRanges, optional
        Scheduled ranges ``[K_min, K_max]`` [A/m, V/m, ...] of the envelope; default those
        of ``compared``, so the report analyses what the time-domain comparison runs.
    ranges_source : str
        Label of ``ranges`` (default: the compared strategy's source, or "given").
    compared : Strategy, optional
        The compared intelligent strategy (default the stored tuned set): its ranges for
        the envelope, its trajectory generator (omega_tr [rad/s], zeta_tr) for the
        feed-forward analysis, and its worst-case margins with the force loops included
        (:func:`hasctl.analysis.frozen.robustness`).
    validate : bool
        Run the sine-stream validation and the broadband comparison on the nonlinear loop
        (default true).
    workers : int
        Worker processes of the validation's runs.
    progress : callable, bool or None
        None: a tqdm bar of the analyses on a terminal, quiet otherwise; False: quiet; a
        callable: ``progress(done)`` after each of the :func:`study_steps` analyses
        (:func:`hasctl._progress.progress_bar`).
    noise_study : bool
        Add the broadband comparison's noise study (typical sensors, 20 analysed periods
        per loop; ``hasctl frequency --broadband``).

    Returns
    -------
    LinearStudy
    """
    from .._progress import progress_bar
    from .frozen import robustness
    from .sweep import discrete_margins, validation_study
    t0 = time.perf_counter()
    update, close = progress_bar(progress, study_steps(validate), 0, "frequency", "analysis")
    steps = iter(range(1, study_steps(validate) + 1))

    def tick():
        update(next(steps))
    try:
        if compared is None:
            from ..controllers.tuned import tuned_intelligent
            compared = tuned_intelligent()
        plant = Plant(params)
        la = loop_analysis(plant, gains, requirements=requirements, quick=quick)
        tick()
        bode = plant_bode(plant)
        gof = {k: gang_of_four(plant, gains, k) for k in ("sha", "ema")}
        cr = command_response(plant, gains, t_final=1.0 if quick else 2.0)
        tick()
        factors = (0.8, 1.2) if quick else (0.8, 0.9, 1.1, 1.2)
        tp = compared.trajectory_params
        ffa = feedforward_analysis(params, gains, factors=factors, omega_tr=tp.omega,
                                   zeta_tr=tp.zeta)
        tick()
        if ranges is None:
            ranges = compared.ranges
            ranges_source = ranges_source or (f"the compared intelligent strategy "
                                               f"({compared.gains.source})")
        ranges_source = ranges_source or "given"
        env = gain_envelope(plant, ranges, n_interior=8 if quick else 64, quick=quick,
                            requirements=requirements)
        tick()
        rob = robustness(compared.replace(ranges=ranges), params, requirements=requirements)
        tick()
        sr = parameter_sensitivity(params, gains, factors=factors, quick=quick)
        tick()
        disc = {k: discrete_margins(k, gains, params, quick=quick) for k in ("sha", "ema")}
        tick()
        val = bb = None
        if validate:
            from .broadband import broadband_comparison
            val = validation_study(gains, params, quick, workers)
            bb = broadband_comparison(gains, params, noise_periods=20 if noise_study else 0,
                                      quick=quick)
            tick()
    finally:
        close()
    return LinearStudy(params=params, gains=gains, requirements=requirements, quick=bool(quick),
                       plant=plant, loops=la, bode=bode, gang_of_four=gof, command=cr,
                       feedforward=ffa, envelope=env, ranges_source=ranges_source,
                       robustness=rob, sensitivity=sr,
                       runtime_s=time.perf_counter() - t0, discrete=disc, validation=val,
                       broadband=bb)


def study_steps(validate: bool = True) -> int:
    """Steps :func:`linear_study` reports to its ``progress``: the loops; the plant, gang of
    four and command response; the feed-forward; the envelope; the robustness; the
    sensitivity; the discrete margins; the validation and the broadband comparison (8, or
    7 without them)."""
    return 8 if validate else 7
