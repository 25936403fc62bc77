"""``[vic]``: the parameters of the variable-impedance skill (Wu & Billard), validated.

::

    [vic]
    enabled = true          # fit it beside the DMP skill when the demos allow
    required = false        # true: refuse (exit 1) when it cannot be fitted
    seds_components = "auto"  # or K: the fewest of 1-8 within 10 % of the best velocity MSE
    seds_components_per_phase = ""  # or "K1,K2,K3": phases 1, 2, 3 (DS2, DS1, DS3)
    seds_objective = "convex"  # position gates + convex gains; "mse"/"likelihood": joint SLSQP
    seds_smooth_s = 0.0     # > 0: Savitzky-Golay velocities over this window, s
    seds_onset_s = "auto"   # the idle head cut at the motion's onset: "auto" (a window from
                            # the demos' tremor), > 0 a window in s, 0 keeps the head
    seds_select = ""        # "data" / "cv": K by CV-BIC / CV position RMSE, onset from the tremor
    gain_a = 3.0            # a of eq. (14)
    v_max_m_s = 0.2         # the paper's speed limit
    damping_max_n_s_m = 160.0
    phi_m = 0.005           # φ of eq. (6)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

from cutpipe.core.config import Config
from cutpipe.core.errors import ConfigError
from cutpipe.vic.phases import PhaseParams

__all__ = ["VicParams", "vic_params"]


@dataclass(frozen=True)
class VicParams:
    """Hyper-parameters, gains and limits of the variable-impedance skill.

    Attributes
    ----------
    enabled, required : bool
        Fit the skill; refuse the fit when it cannot be (else a warning).
    contact_force_n, min_contact_s, smooth_s, min_phase_samples, depth_fraction
        The phase segmentation (:class:`cutpipe.vic.phases.PhaseParams`).
    seds_components : "auto" or int
        ``"auto"`` (the default): per phase the fewest components of
        :data:`cutpipe.vic.seds.K_AUTO` whose velocity MSE is within
        :data:`cutpipe.vic.seds.K_BAND` of the least (:func:`cutpipe.vic.seds.fit_auto`;
        the ``"convex"`` objective only).
    seds_components_per_phase : str
        ``"K1,K2,K3"``: the components of phases 1, 2, 3 (DS2, DS1, DS3), each ≥ 1;
        empty: ``seds_components`` for all three. See :meth:`components`.
    seds_objective : "convex", "mse" or "likelihood"
        The SEDS fit (:class:`cutpipe.vic.seds.SEDS`): ``"convex"`` (the default) fits the
        gates to the positions and the gains as the one solution of a convex problem, so
        the skill does not move with the last bits of the arithmetic; ``"mse"`` and
        ``"likelihood"`` are the paper's joint fit, whose result can.
    seds_smooth_s : float, s
        0: the DS data's velocities by ``numpy.gradient``; > 0: a Savitzky–Golay
        derivative over this window and the idle head cut at the motion's onset
        (:func:`cutpipe.vic.motion.moving_part`). Off by default: it fits the demos
        closer, but the closed loop is not yet validated with it (docs/variable-impedance.md).
    seds_onset_s : "auto" or float, s
        > 0: each phase's idle head is cut at the motion's onset found on a Savitzky–Golay
        speed over this window, whatever ``seds_smooth_s`` (the SEDS toolbox trims the
        demos' still parts too; the plain gradient's tremor hides the onset). ``"auto"``
        (the default): the shortest window that hides the demos' tremor
        (:func:`cutpipe.vic.seds_select.onset_window_s`). 0: the idle head is kept (the
        default until issue 13l: a first-order DS cannot wait, and the head's pause was
        fitted as slowness).
    seds_select : "", "data" or "cv"
        ``"data"``: each phase's K by cross-validated BIC over 1..4 (``"cv"``: by
        leave-one-demo-out position RMSE) and the onset window from the demos' tremor band
        (:mod:`cutpipe.vic.seds_select`), in place of ``seds_components*`` and
        ``seds_onset_s`` (``seds_smooth_s`` still applies).
    gain_a : float
        ``a`` of eq. (14): controller damping = a × the learned arm damping.
    v_max_m_s : float, m/s
    damping_max_n_s_m, damping_min_n_s_m : float, N·s/m
        Bounds of the controller's damping eigenvalues (and of the damping estimate).
    phi_m, reach_m, return_tol_m, follow_tau_s : float
        The coupled DS's switch (:class:`cutpipe.vic.coupled.CoupledParams`).
    va_epsilon_m : float, m
        ε of eq. (11).
    tank_max_j, tank_threshold_j, tank_s0_j : float, J
        ``s_m``, ``θ_s`` and ``s(0)`` of the energy tank (eqs. (18)–(20), (27)).
    random_state : int
    """

    enabled: bool = True
    required: bool = False
    contact_force_n: float = 1.0
    min_contact_s: float = 0.2
    smooth_s: float = 0.1
    min_phase_samples: int = 5
    depth_fraction: float = 0.75
    seds_components: int | str = "auto"
    seds_components_per_phase: str = ""
    seds_objective: str = "convex"
    seds_smooth_s: float = 0.0
    seds_onset_s: float | str = "auto"
    seds_select: str = ""
    gain_a: float = 3.0
    v_max_m_s: float = 0.2
    damping_max_n_s_m: float = 160.0
    damping_min_n_s_m: float = 30.0
    phi_m: float = 0.005
    reach_m: float = 0.002
    return_tol_m: float = 0.001
    follow_tau_s: float = 0.5
    va_epsilon_m: float = 0.002
    tank_max_j: float = 2.0
    tank_threshold_j: float = 1.5
    tank_s0_j: float = 1.5
    random_state: int = 0

    def components(self) -> int | str | tuple[int, int, int]:
        """The SEDS components: ``"auto"``, one K for all phases, or (DS2, DS1, DS3)'s."""
        if not self.seds_components_per_phase:
            return self.seds_components
        k = tuple(int(v) for v in self.seds_components_per_phase.split(","))
        return (k[0], k[1], k[2])

    def phase_params(self) -> PhaseParams:
        """The segmentation's parameters."""
        keys = {f.name for f in fields(PhaseParams)}
        return PhaseParams(**{k: v for k, v in asdict(self).items() if k in keys})


def vic_params(config: Config) -> VicParams:
    """Validate ``config``'s ``[vic]`` table.

    Raises
    ------
    ConfigError
        An unknown key or a value of the wrong type or range, naming ``[vic] key``.
    """
    raw: Mapping[str, Any] = config.stages.get("vic", {})
    where = config.source or "config"
    defaults = VicParams()
    values: dict[str, Any] = {}
    for key, value in raw.items():
        if key not in {f.name for f in fields(VicParams)}:
            known = ", ".join(f.name for f in fields(VicParams))
            raise ConfigError(f"{where}: [vic] {key}: unknown key; known keys: {known}")
        want = type(getattr(defaults, key))
        if key == "seds_onset_s":
            if value != "auto" and (
                isinstance(value, bool) or not isinstance(value, int | float) or value < 0
            ):
                raise ConfigError(
                    f'{where}: [vic] seds_onset_s: expected "auto" or a float >= 0 (s), '
                    f"got {value!r}"
                )
            values[key] = value if value == "auto" else float(value)
            continue
        if key == "seds_components":
            if value != "auto" and (
                isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 8
            ):
                raise ConfigError(
                    f'{where}: [vic] seds_components: expected "auto" or an integer 1-8, '
                    f"got {value!r}"
                )
            values[key] = value
            continue
        ok = (
            isinstance(value, bool)
            if want is bool
            else isinstance(value, str)
            if want is str
            else isinstance(value, int | float) and not isinstance(value, bool)
        )
        if want is int and (not isinstance(value, int) or isinstance(value, bool) or value < 1):
            ok = False
        if want is float and ok and value < 0:
            ok = False
        if not ok:
            raise ConfigError(
                f"{where}: [vic] {key}: expected {want.__name__}"
                + (" >= 0" if want in (int, float) else "")
                + f", got {value!r}"
            )
        values[key] = float(value) if want is float else value
    if values.get("seds_objective", "convex") not in ("convex", "mse", "likelihood"):
        raise ConfigError(
            f"{where}: [vic] seds_objective: expected 'convex', 'mse' or 'likelihood', "
            f"got {values['seds_objective']!r}"
        )
    if (
        values.get("seds_components", "auto") == "auto"
        and values.get("seds_objective", "convex") != "convex"
        and not values.get("seds_components_per_phase")
    ):
        raise ConfigError(
            f'{where}: [vic] seds_components = "auto" needs seds_objective = "convex"; '
            "set seds_components to an integer for the joint fit"
        )
    if values.get("seds_select", "") not in ("", "data", "cv"):
        raise ConfigError(
            f"{where}: [vic] seds_select: expected '', 'data' or 'cv', "
            f"got {values['seds_select']!r}"
        )
    per = str(values.get("seds_components_per_phase", ""))
    parts = [v.strip() for v in per.split(",")] if per else []
    if per and (len(parts) != 3 or not all(v.isdigit() and int(v) >= 1 for v in parts)):
        raise ConfigError(
            f"{where}: [vic] seds_components_per_phase: expected three integers >= 1 for "
            f'phases 1, 2, 3 (DS2, DS1, DS3) like "1,3,3", or "", got {per!r}'
        )
    if per:
        values["seds_components_per_phase"] = ",".join(parts)
    return VicParams(**values)
