"""``[fit]``: the parameters of the fit stage, validated field by field.

Flat keys set the latent model and the DMP; the admittance parameters of the
skill (M, K, Γ of docs/method.md §6, one value per end-effector axis x, y, z, rx,
ry, rz) live in the nested table ``[fit.admittance]``::

    [fit]
    latent_dim = "auto"      # or an integer >= 1
    components = "auto"      # or an integer K, "bic", or "paper" (K = 10, k-means + EM)
    gmm = "slices_em"        # or "slices", "kmeans_em" (the paper's)
    [fit.admittance]
    M = [2.0, 2.0, 2.0, 0.05, 0.05, 0.05]
    K = "height"             # the default: on the cut's normal sigma_F,n / height_uncertainty_m,
                             # the other axes 500 N/m, 20 N·m/rad (docs/fit.md)
    # K = 500.0               # a scalar number applies to all six axes
    # K = "demos"             # x, y, z from the demos' force/position spreads (eq. S)
    # K = [500, 500, "height", 20, 20, 20]   # words on x, y, z, numbers elsewhere
    height_uncertainty_m = 0.03   # the rigid medium's height uncertainty of "height", m
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from cutpipe.core.config import Config, check_params, unknown_key
from cutpipe.core.errors import ConfigError

__all__ = [
    "COMPONENT_WORDS",
    "GMM_METHODS",
    "K_NUMBERS",
    "K_WORDS",
    "PAPER_COMPONENTS",
    "FitParams",
    "fit_params",
]

#: The ways of building the GMM (see :mod:`cutpipe.learn.gmr`).
GMM_METHODS = ("slices", "slices_em", "kmeans_em")
#: The words ``[fit] components`` and ``--components`` accept besides an integer.
COMPONENT_WORDS = ("auto", "bic", "paper")
#: K of ``components = "paper"`` (the paper's GMM).
PAPER_COMPONENTS = 10

Six = tuple[float, float, float, float, float, float]
#: Six stiffnesses: numbers, or on x, y, z the words of :data:`K_WORDS`.
SixK = tuple[float | str, float | str, float | str, float | str, float | str, float | str]
#: The rules ``[fit.admittance] K`` takes besides numbers (cutpipe.learn.demo_stiffness.K_MODES).
K_WORDS = ("demos", "height")
#: The stiffness of every axis a word does not set (N/m, N·m/rad), and of all six when
#: the demos give no contact sample for the word to be resolved on.
K_NUMBERS: Six = (500.0, 500.0, 500.0, 20.0, 20.0, 20.0)


@dataclass(frozen=True)
class FitParams:
    """Hyper-parameters of ``cutpipe fit`` (the ``[fit]`` TOML table).

    Attributes
    ----------
    latent_dim : "auto" or int
        PCA dimension; ``"auto"`` takes the smallest that reconstructs the
        demos within ``recon_tol_m`` and ``recon_tol_rad`` (1 is the paper's).
    recon_tol_m : float, m
        Largest mean position error of the PCA encode-decode for ``auto``.
    recon_tol_rad : float, rad
        Largest mean orientation error of the PCA encode-decode for ``auto``.
    components : int, "auto", "bic" or "paper"
        GMM components K on ``[t, z]``. ``"auto"`` (the default): the smallest
        K whose GMR reference lies within ``gmr_tol_m`` of the pointwise mean
        of the demos (else the closest K); ``"bic"``: the K of least BIC (a
        density criterion: it does not look at the reference's accuracy);
        ``"paper"``: the paper's K = 10 with k-means + EM, whatever ``gmm`` says.
    gmm : "slices", "slices_em" or "kmeans_em"
        How the GMM is built (see :mod:`cutpipe.learn.gmr`): the moments of K
        equal time slices, those refined by EM (``"slices_em"``, the default),
        or k-means + EM (the paper's).
    bic_min, bic_max : int
        Range of K searched by ``"bic"`` and ``"auto"``.
    gmr_tol_m : float, m
        Largest mean distance of the GMR reference to the demos' pointwise mean, for ``"auto"``.
    reg_covar : float
        Added to the GMM covariance diagonals (units of ``t`` s² and of ``z``²).
    random_state : int
        Seed of the GMM's k-means initialisation (``gmm = "kmeans_em"``).
    ref_dt_s : float, s
        Step of the dense reference grid the DMP learns from and rolls out on.
    n_basis : int
        Gaussian basis functions per DMP dimension.
    width_factor : float
        β of the basis widths ``h_n = β / (c_{n+1} − c_n)²``.
    stiffness, damping : float
        DMP gains K_p (= K_o) and D_p (= D_o), phase-time units.
    admittance_M, admittance_K, admittance_Gamma : six floats
        Virtual inertia (kg, kg·m²), stiffness (N/m, N·m/rad) and stiffness
        factors (1) per end-effector axis, copied into the skill. ``admittance_K``
        may hold, on x, y, z, the words ``"demos"`` (eq. S of
        :mod:`cutpipe.learn.demo_stiffness`: the demos' force spread over their
        position spread) or ``"height"`` (eq. H: the demos' force spread over
        ``admittance_height_uncertainty_m``), resolved on the aligned demos by
        the fit; six times one word is the config's scalar word (``"demos"`` on
        x, y, z; ``"height"`` on the cut's normal only; the other axes :data:`K_NUMBERS`).
        Default ``"height"``: IVAC's force grows by one demonstrated force spread when
        the rigid medium lies Δh off its demonstrated height (docs/fit.md).
    admittance_height_uncertainty_m : float, m
        Δh of ``"height"``: how far the rigid medium may lie from its demonstrated height.
    """

    latent_dim: str | int = "auto"
    recon_tol_m: float = 0.001
    recon_tol_rad: float = 0.005
    components: str | int = "auto"
    gmm: str = "slices_em"
    bic_min: int = 2
    bic_max: int = 30
    gmr_tol_m: float = 0.001
    reg_covar: float = 1e-6
    random_state: int = 0
    ref_dt_s: float = 0.01
    n_basis: int = 200
    width_factor: float = 3.0
    stiffness: float = 400.0
    damping: float = 40.0
    admittance_M: Six = (2.0, 2.0, 2.0, 0.05, 0.05, 0.05)
    admittance_K: SixK = ("height",) * 6
    admittance_Gamma: Six = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    admittance_height_uncertainty_m: float = 0.03

    @property
    def gmm_method(self) -> str:
        """The GMM method in effect: ``"kmeans_em"`` for ``components = "paper"``, else ``gmm``."""
        return "kmeans_em" if self.components == "paper" else self.gmm

    def as_dict(self) -> dict[str, Any]:
        """The parameters as plain JSON data (for manifests and hashing)."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


_FLAT = tuple(f.name for f in fields(FitParams) if not f.name.startswith("admittance_"))
_ADMITTANCE = ("M", "K", "Gamma", "height_uncertainty_m")
_INTS = ("bic_min", "bic_max", "random_state", "n_basis")

#: Ranges a type cannot say (see :func:`cutpipe.core.config.check_params`): the
#: reference has duration / ref_dt_s samples and the DMP a samples x n_basis
#: design matrix, both within :data:`cutpipe.core.config.MAX_SAMPLES`.
BOUNDS = {
    "ref_dt_s": (1e-4, 1.0, "a memory bound: at most 10^4 reference samples per second"),
    "n_basis": (2, 10_000, "a memory bound"),
    "bic_max": (1, 200, "GMMs fitted"),
    "components": (1, 200, "GMM components"),
    "latent_dim": (1, 12, "at most the 12 features"),
    "random_state": (0, 2**32 - 1, "a numpy seed"),
    "admittance_height_uncertainty_m": (1e-4, 1.0, "a rigid medium within 1 m of its demos"),
}


def _fail(where: str, key: str, msg: str) -> ConfigError:
    return ConfigError(f"{where}: [fit] {key}: {msg}")


def _number(where: str, key: str, value: Any, positive: bool = True) -> float:
    ok = not isinstance(value, bool) and isinstance(value, int | float)
    if not ok or (positive and not value > 0) or (not positive and value < 0):
        kind = "a positive number" if positive else "a number >= 0"
        raise _fail(where, key, f"expected {kind}, got {value!r}")
    return float(value)


def _six(where: str, key: str, value: Any) -> Six:
    vals = value if isinstance(value, list) else [value] * 6
    if len(vals) != 6:
        raise _fail(where, key, f"expected a number or 6 numbers, got {value!r}")
    out = tuple(_number(where, key, v) for v in vals)
    return (out[0], out[1], out[2], out[3], out[4], out[5])


def _stiffness(where: str, value: Any) -> SixK:
    """``[fit.admittance] K``: a number, a word, or six of them (words on x, y, z only)."""
    key = "admittance.K"
    vals = value if isinstance(value, list) else [value] * 6
    words = " or ".join(repr(w) for w in K_WORDS)
    if len(vals) != 6 or any(isinstance(v, str) and v not in K_WORDS for v in vals):
        raise _fail(where, key, f"expected a positive number, {words}, or 6 of them, got {value!r}")
    if not isinstance(value, str) and any(isinstance(v, str) for v in vals[3:]):
        raise _fail(where, key, f"{words} go on x, y, z (the first three), got {value!r}")
    out = [v if isinstance(v, str) else _number(where, key, v) for v in vals]
    if isinstance(value, str):
        return (value, value, value, value, value, value)
    return (out[0], out[1], out[2], out[3], out[4], out[5])


def _choice(where: str, key: str, value: Any, *words: str) -> str | int:
    if value in words:
        return str(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        names = " or ".join(repr(w) for w in words)
        raise _fail(where, key, f"expected {names} or an integer >= 1, got {value!r}")
    return value


def fit_params(
    config: Config, latent_dim: str | int | None = None, components: str | int | None = None
) -> FitParams:
    """Validate ``config``'s ``[fit]`` table, then apply command-line overrides.

    Raises
    ------
    ConfigError
        On an unknown key or a wrong value, naming ``[fit] key``.
    """
    raw: Mapping[str, Any] = config.stages.get("fit", {})
    where = config.source or "config"
    values: dict[str, Any] = {}
    for key, value in raw.items():
        if key == "admittance":
            if not isinstance(value, dict):
                raise _fail(where, key, "expected a table [fit.admittance]")
            for k, v in value.items():
                if k not in _ADMITTANCE:
                    raise _fail(where, f"admittance.{k}", unknown_key(k, _ADMITTANCE))
                if k == "K":
                    values["admittance_K"] = _stiffness(where, v)
                elif k == "height_uncertainty_m":
                    values[f"admittance_{k}"] = _number(where, f"admittance.{k}", v)
                else:
                    values[f"admittance_{k}"] = _six(where, f"admittance.{k}", v)
        elif key not in _FLAT:
            raise _fail(where, key, unknown_key(key, (*_FLAT, "admittance")))
        elif key == "latent_dim":
            values[key] = _choice(where, key, value, "auto")
        elif key == "components":
            values[key] = _choice(where, key, value, *COMPONENT_WORDS)
        elif key == "gmm":
            if value not in GMM_METHODS:
                names = ", ".join(repr(m) for m in GMM_METHODS)
                raise _fail(where, key, f"expected one of {names}, got {value!r}")
            values[key] = value
        elif key in _INTS:
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise _fail(where, key, f"expected an integer >= 0, got {value!r}")
            values[key] = value
        else:
            values[key] = _number(where, key, value)
    params = FitParams(**values)
    check_params(params, "fit", where, BOUNDS)
    if params.n_basis < 2 or params.bic_min < 1 or params.bic_max < params.bic_min:
        raise _fail(where, "n_basis/bic_min/bic_max", "need n_basis >= 2, 1 <= bic_min <= bic_max")
    if latent_dim is not None:
        params = replace(params, latent_dim=_parse_cli(latent_dim, ("auto",), "--latent-dim"))
    if components is not None:
        params = replace(params, components=_parse_cli(components, COMPONENT_WORDS, "--components"))
    return params


def _parse_cli(value: str | int, words: tuple[str, ...], option: str) -> str | int:
    if value in words:
        return str(value)
    names = " or ".join(repr(w) for w in words)
    try:
        n = int(value)
    except ValueError:
        raise ConfigError(f"{option}: expected {names} or an integer >= 1, got {value!r}") from None
    if n < 1:
        raise ConfigError(f"{option}: expected {names} or an integer >= 1, got {value!r}")
    return n
