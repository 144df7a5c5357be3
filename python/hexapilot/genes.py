"""The genes of the controllers: their names, admissible intervals and default search bounds.

Gene order (docs/mechanism.md, from the C++ ``hexapilot._core.gene_names``)
--------------------------------------------------------------------------
CTC, 12 genes: ``kv1, kp1, kv2, kp2, ..., kv6, kp6`` (axis n = x, y, z, theta, phi, psi).
NCT, 16 genes: those 12, then ``alpha1, alpha2, delta1, delta2``.

Default bounds (:data:`DEFAULT_BOUNDS`), per gene kind
------------------------------------------------------
========  ===============  ======  ===================================================
gene      bounds           unit    why
========  ===============  ======  ===================================================
kv<n>     [10, 250]        1/s     Tables III-IV: 25 ... 197
kp<n>     [50, 10000]      1/s^2   Tables III-IV: 157 ... 9710
alpha1    [0.5, 1.0]       -       Eq. 30, the stability interval (Section 4)
alpha2    [1.0, 1.5]       -       Eq. 31, the stability interval
delta1    [1e-3, 1.5]      m, rad  Eq. 30 threshold, > 0; Table IV: 0.03 ... 1.47
delta2    [1e-3, 1.5]      m/s     Eq. 31 threshold, > 0; Table IV: 0.03 ... 0.3
========  ===============  ======  ===================================================

For the angular axes (n = 4, 5, 6) the error is in rad, so delta1 is in rad and delta2 in
rad/s there; the same delta serves all six axes, as in the paper.

The augmented controllers (docs/adaptive.md)
--------------------------------------------
``integral_ctc``, ``integral_nct``, ``adaptive_ctc`` and ``neuro_fuzzy`` take their outer loop's
genes (CTC's 12 or NCT's 16), then their augmentation's; the names and the bounds of those are
the C++ core's (``_core.gene_names``, ``_core.adaptation_gene_bounds``, read at import into
:data:`DEFAULT_BOUNDS`):

=================  ============  ===============  ==============================================
gene               bounds        unit             why
=================  ============  ===============  ==============================================
ki<n>              [0, 2e4]      1/s^3            PID outer loop; each row also needs
                                                  ki < kv kp (Hurwitz), checked per row
rate_mass          [0, 200]      kg s^2/m^2       P of theta_hat_dot = P Y^T s; default 20
rate_first_moment  [0, 20]       kg s^2           default 0.5
rate_inertia       [0, 2]        kg m^2 s^2       default 0.05
gamma<n>           [0, 2e4]      1/s^2            fuzzy consequents' rate; default 2000
=================  ============  ===============  ==============================================

0 is admissible for these (it switches the augmentation off on that gene). The adaptive law
needs a real Lambda, kv^2 >= 4 kp on every axis: within the default box kv in [10, 250],
kp in [50, 1e4] 48 % of uniform draws of one axis satisfy it and 1.3 % of whole gene
vectors (all six axes), so
``adaptive_ctc`` searches kv in [40, 250] 1/s and kp in [50, 2500] 1/s^2
(:data:`CONTROLLER_BOUNDS`): 86 % of uniform draws per axis and about 40 % of whole vectors
pass (every kv >= 100 does), and the paper's critically damped Table III path-1 gains lie on
the edge kv^2 = 4 kp inside it except kv4 = 38.3. Rows that break a per-row condition
(ki >= kv kp, kv^2 < 4 kp) cost inf in :class:`hexapilot.tuning.TuningProblem` without
being simulated (the core's own check decides).

Pilot-aware bounds (:data:`PILOT_BOUNDS`)
-----------------------------------------
With the pilot block of Eq. 44 in the loop (default T = 0.2 s, t_lag = 0.1 s), the error
dynamics per axis are e'' + H_e(s) (kv e' + kp e) = 0, stable only for small gains: the lag
alone needs kv > t_lag kp (Routh) and the delay shrinks the region further. The loop
tolerates T = 0.2 s only for about kv in [0.5, 5] 1/s and kp below about 5 1/s^2 (total
delay tolerated: kv = 1, kp = 0.5: 0.94 s; kv = 2, kp = 1: 0.56 s; kv = 60, kp = 900: 17 ms).
So pilot-aware tuning draws kv in [0.1, 5] 1/s and kp in [0.01, 5] 1/s^2 (the other genes
keep their default bounds): 85 % of uniform draws of one axis are then stable with the
default pilot, and 36 % of whole gene vectors (all six axes); with kv, kp up to 10 it would
be 27 % and 0 %.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence

import numpy as np

from hexapilot import _core

__all__ = [
    "AUGMENTATION_KINDS",
    "AUGMENTED",
    "AXES",
    "AXIS_KINDS",
    "BASE_CONTROLLERS",
    "CONTROLLERS",
    "CONTROLLER_BOUNDS",
    "CUEING_BOUNDS",
    "CUEING_UNITS",
    "DEFAULT_BOUNDS",
    "GENE_KINDS",
    "PILOT_BOUNDS",
    "STABILITY_INTERVALS",
    "GeneBounds",
    "check_bounds",
    "check_controller",
    "cueing_bounds",
    "default_bounds",
    "gene_bounds",
    "gene_interval",
    "gene_kind",
    "gene_names",
    "interval_text",
    "washout_field",
    "washout_unit",
]

CONTROLLERS = tuple(_core.controller_names())
"""Every controller name the core knows, the core's order (``_core.controller_names``)."""

BASE_CONTROLLERS = CONTROLLERS[:2]
"""The paper's controllers: CTC (Eq. 27) and NCT (Eqs. 30-32)."""

AUGMENTED = CONTROLLERS[2:]
"""The augmented controllers for unknown payloads (docs/adaptive.md, :mod:`hexapilot.adaptive`):
integral_ctc, integral_nct, adaptive_ctc, neuro_fuzzy."""

AXES = ("x", "y", "z", "theta", "phi", "psi")
"""Task-space axes, in the order of u (docs/mechanism.md)."""

AXIS_KINDS = ("kv", "kp", "ki", "gamma")
"""Kinds of per-axis genes (``kv3``, ``ki3``, ``gamma3``): one gene per axis n = 1..6."""


def _augmentation_bounds() -> dict[str, tuple[float, float]]:
    """Per gene kind, the C++ core's bounds of the augmentations' genes (one place: the core)."""
    out: dict[str, tuple[float, float]] = {}
    for c in AUGMENTED:
        bounds = _core.adaptation_gene_bounds(c)
        names = list(_core.gene_names(c))[-len(bounds) :]
        for n, b in zip(names, bounds):
            kind = n.rstrip("0123456789") if n.rstrip("0123456789") in AXIS_KINDS else n
            b = (float(b[0]), float(b[1]))
            if out.get(kind, b) != b:
                raise RuntimeError(
                    f"the core gives gene kind {kind!r} two bounds: {out[kind]}, {b}"
                )
            out[kind] = b
    return out


_AUGMENTATION_BOUNDS = _augmentation_bounds()

AUGMENTATION_KINDS = tuple(_AUGMENTATION_BOUNDS)
"""Kinds of the augmentations' genes (integral gains, adaptation rates), >= 0."""

GENE_KINDS = ("kv", "kp", "alpha1", "alpha2", "delta1", "delta2", *AUGMENTATION_KINDS)
"""Kinds of genes: the per-axis gains kv<n>, kp<n>, NCT's four shared shape genes, and the
augmentations' (module docstring)."""

STABILITY_INTERVALS: dict[str, tuple[float, float]] = {"alpha1": (0.5, 1.0), "alpha2": (1.0, 1.5)}
"""Closed intervals of the NCT exponents for which Section 4 proves stability (Eqs. 30-31).

The C++ controller (control.cpp) checks the same interval when an NCT is built; the binding
does not expose it as data, so this is the one Python copy. Every other gene (gains and
thresholds) must be > 0."""

DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "kv": (10.0, 250.0),  # 1/s, Tables III-IV
    "kp": (50.0, 10000.0),  # 1/s^2, Tables III-IV
    "alpha1": STABILITY_INTERVALS["alpha1"],  # Eq. 30 stability interval
    "alpha2": STABILITY_INTERVALS["alpha2"],  # Eq. 31 stability interval
    "delta1": (1e-3, 1.5),  # m (rad on the angles), Eq. 30
    "delta2": (1e-3, 1.5),  # m/s (rad/s on the angles), Eq. 31
    **_AUGMENTATION_BOUNDS,  # the core's (module docstring)
}
"""Default bounds per gene kind (lower, upper), at the scale of the paper's Tables III-IV."""

CONTROLLER_BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    "adaptive_ctc": {"kv": (40.0, 250.0), "kp": (50.0, 2500.0)},  # kv^2 >= 4 kp (docstring)
}
"""Per controller, default bounds that differ from :data:`DEFAULT_BOUNDS` (module docstring)."""

PILOT_BOUNDS: dict[str, tuple[float, float]] = {
    **DEFAULT_BOUNDS,
    "kv": (0.1, 5.0),  # 1/s: the pilot loop tolerates T = 0.2 s for kv ~ 0.5..5
    "kp": (0.01, 5.0),  # 1/s^2: ... and kp below ~5
}
"""Pilot-aware bounds: admit the small gains that survive the default pilot (module doc)."""


def default_bounds(controller: str, pilot_aware: bool = False) -> dict[str, tuple[float, float]]:
    """The default bounds per gene kind of a controller: {kind: (lower, upper)}.

    :data:`DEFAULT_BOUNDS` overlaid with the controller's :data:`CONTROLLER_BOUNDS`; with
    ``pilot_aware``, :data:`PILOT_BOUNDS`' kv and kp win (the pilot's stability limit is the
    stronger one).

    Parameters
    ----------
    controller : str
        A name of :data:`CONTROLLERS` (any case).
    pilot_aware : bool
        Use the pilot-aware kv, kp bounds.
    """
    out = {**DEFAULT_BOUNDS, **CONTROLLER_BOUNDS.get(check_controller(controller), {})}
    if pilot_aware:
        out.update({k: PILOT_BOUNDS[k] for k in ("kv", "kp")})
    return out


def check_controller(controller: str) -> str:
    """The controller name in lower case; ValueError unless it is one of :data:`CONTROLLERS`.

    Parameters
    ----------
    controller : str
        A controller name (any case).
    """
    if not isinstance(controller, str) or controller.lower() not in CONTROLLERS:
        raise ValueError(
            f"controller: unknown controller {controller!r}; expected one of {', '.join(CONTROLLERS)}"
        )
    return controller.lower()


def gene_names(controller: str) -> tuple[str, ...]:
    """Names of the genes of a controller, in gene order (from the C++ core).

    Parameters
    ----------
    controller : {"ctc", "nct", "integral_ctc", "integral_nct", "adaptive_ctc", "neuro_fuzzy"}
        The controller (any case); the augmented ones are docs/adaptive.md's.

    Returns
    -------
    tuple of str
        ``("kv1", "kp1", ..., "kv6", "kp6")`` for CTC (12), plus
        ``("alpha1", "alpha2", "delta1", "delta2")`` for NCT (16); an augmented controller's
        outer-loop genes, then its augmentation's (adaptation rates, integral gains).
    """
    if not isinstance(controller, str):
        raise ValueError(f"controller: expected a controller name, got {controller!r}")
    try:
        return tuple(_core.gene_names(controller.lower()))
    except ValueError as exc:
        raise ValueError(f"controller: {exc}") from None


def gene_kind(name: str) -> str:
    """The kind of a gene: ``"kv3"`` -> ``"kv"``, ``"ki2"`` -> ``"ki"``, ``"alpha1"`` -> ``"alpha1"``.

    Parameters
    ----------
    name : str
        A gene name of :func:`gene_names`.
    """
    stem = name.rstrip("0123456789")
    return stem if stem in AXIS_KINDS and stem != name else name


def gene_interval(name: str) -> tuple[float, float, bool]:
    """Admissible interval of a gene (or gene kind): (lower, upper, lower_is_open).

    Parameters
    ----------
    name : str
        A gene name (``"kp3"``) or kind (``"kp"``).

    Returns
    -------
    (float, float, bool)
        The NCT exponents: their closed :data:`STABILITY_INTERVALS`; the augmentations'
        genes (:data:`AUGMENTATION_KINDS`) [0, inf); every other gene (0, inf), open at 0.
    """
    kind = gene_kind(name)
    if kind in STABILITY_INTERVALS:
        lo, hi = STABILITY_INTERVALS[kind]
        return lo, hi, False
    return 0.0, math.inf, kind not in AUGMENTATION_KINDS


def interval_text(name: str) -> str:
    """The admissible interval of a gene as text: ``"[0.5, 1]"`` or ``"(0, inf)"``.

    Parameters
    ----------
    name : str
        A gene name or kind.
    """
    lo, hi, open_lo = gene_interval(name)
    right = "inf)" if hi == math.inf else f"{hi:g}]"
    return f"{'(' if open_lo else '['}{lo:g}, {right}"


def admissible(name: str, value: float) -> bool:
    """Whether ``value`` is finite and within the admissible interval of gene ``name``.

    Parameters
    ----------
    name : str
        A gene name or kind.
    value : float
        The gene's value (unit of the gene).
    """
    lo, hi, open_lo = gene_interval(name)
    if not math.isfinite(value):
        return False
    return (lo < value if open_lo else lo <= value) and value <= hi


def check_gene_bounds(name: str, lo: float, hi: float) -> None:
    """Raise ValueError naming ``name`` if [lo, hi] is not admissible for that gene.

    Parameters
    ----------
    name : str
        A gene name or kind.
    lo, hi : float
        Lower and upper search bound (unit of the gene).
    """
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"gene {name!r}: bounds must be finite, got [{lo}, {hi}]")
    if lo > hi:
        raise ValueError(f"gene {name!r}: lower bound {lo} > upper bound {hi}")
    if gene_kind(name) in STABILITY_INTERVALS:
        if not (admissible(name, lo) and admissible(name, hi)):
            raise ValueError(
                f"gene {name!r}: bounds [{lo}, {hi}] leave its stability interval "
                f"{interval_text(name)}"
            )
    elif not admissible(name, lo):
        raise ValueError(f"gene {name!r}: lower bound must be in {interval_text(name)}, got {lo}")


def check_bounds(name: str, lo: float, hi: float) -> None:
    """Raise ValueError naming ``name`` if [lo, hi] is not an admissible search box for it.

    Parameters
    ----------
    name : str
        A controller gene or gene kind (:func:`check_gene_bounds`) or a washout parameter
        (``ClassicalWashout.parameter_names``: its documented range, ``ClassicalWashout.bounds``).
    lo, hi : float
        Lower and upper search bound (unit of the gene).
    """
    validity = _washout_validity()
    if name not in validity:
        if gene_kind(name) not in DEFAULT_BOUNDS:
            raise ValueError(
                f"gene {name!r}: not a washout parameter "
                f"({', '.join(_core.ClassicalWashout.parameter_names)}) nor a controller gene"
            )
        check_gene_bounds(name, lo, hi)
        return
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"gene {name!r}: bounds must be finite, got [{lo}, {hi}]")
    if lo > hi:
        raise ValueError(f"gene {name!r}: lower bound {lo:g} > upper bound {hi:g}")
    vlo, vhi, open_lo = validity[name]
    bad_lo = lo <= vlo if open_lo else lo < vlo
    if bad_lo or hi > vhi or (hi == vhi and name == "tilt_limit"):
        left = "(" if open_lo else "["
        right = ")" if name == "tilt_limit" or math.isinf(vhi) else "]"
        raise ValueError(
            f"gene {name!r}: bounds [{lo:g}, {hi:g}] leave its documented range "
            f"{left}{vlo:g}, {vhi:g}{right} (ClassicalWashout.bounds)"
        )


@dataclasses.dataclass(frozen=True)
class GeneBounds:
    """Lower and upper search bounds of a gene vector: a controller's genes, washout parameters
    (motion cueing), or washout parameters then a controller's genes.

    Build one with :func:`gene_bounds` (a controller) or :func:`cueing_bounds` (washout
    parameters). Construction validates every gene (:func:`check_bounds`): bounds finite,
    lower <= upper, gains and thresholds > 0, augmentation genes >= 0, alpha1 within [0.5, 1]
    and alpha2 within [1, 1.5], a washout parameter within its documented range; a violation
    raises ValueError naming the gene. lower == upper fixes a gene.

    Attributes
    ----------
    names : tuple of str
        Gene names, in gene order (:func:`gene_names`, ``ClassicalWashout.parameter_names``).
    lower, upper : ndarray, shape (G,)
        In gene order; units per gene in the module docstring and docs/cueing.md.
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        if isinstance(self.names, str):
            raise ValueError(f"names: expected a sequence of gene names, got {self.names!r}")
        names = tuple(str(n) for n in self.names)
        lower = np.array(self.lower, dtype=float).reshape(-1)
        upper = np.array(self.upper, dtype=float).reshape(-1)
        if lower.shape != (len(names),) or upper.shape != (len(names),):
            raise ValueError(
                f"bounds: {len(names)} genes, got lower {lower.shape} and upper {upper.shape}"
            )
        if len(set(names)) != len(names):
            raise ValueError(f"genes: a gene is named twice in {list(names)}")
        for name, lo, hi in zip(names, lower, upper):
            check_bounds(name, lo, hi)
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @property
    def controller(self) -> str | None:
        """The controller whose genes these are (:data:`CONTROLLERS`), or None (washout genes)."""
        return next((c for c in CONTROLLERS if gene_names(c) == self.names), None)

    @property
    def size(self) -> int:
        """Number of genes G."""
        return len(self.names)

    def contains(self, genes: np.ndarray) -> np.ndarray:
        """Whether each row of ``genes`` (N, G) lies within the bounds: bool (N,).

        Parameters
        ----------
        genes : array, shape (N, G) or (G,)
            Gene vectors in gene order.
        """
        genes = np.atleast_2d(np.asarray(genes, dtype=float))
        return np.all((genes >= self.lower) & (genes <= self.upper), axis=1)

    def check(self, genes: np.ndarray) -> np.ndarray:
        """``genes`` as an (N, G) array, or ValueError naming the first gene outside its bounds.

        Parameters
        ----------
        genes : array, shape (N, G)
            Gene vectors in gene order.
        """
        genes = np.ascontiguousarray(genes, dtype=float)
        if genes.ndim != 2 or genes.shape[1] != self.size:
            raise ValueError(f"genes: expected shape (N, {self.size}), got {genes.shape}")
        bad = np.argwhere(~((genes >= self.lower) & (genes <= self.upper)))
        if bad.size:
            i, j = bad[0]
            raise ValueError(
                f"genes[{i}]: gene {self.names[j]} = {genes[i, j]!r} is outside its bounds "
                f"[{self.lower[j]:g}, {self.upper[j]:g}]"
            )
        return genes

    def to_dict(self) -> dict[str, list[float]]:
        """``{gene name: [lower, upper]}``, in gene order (JSON-serialisable)."""
        return {n: [float(lo), float(hi)] for n, lo, hi in zip(self.names, self.lower, self.upper)}

    @classmethod
    def from_dict(
        cls, bounds: Mapping[str, Sequence[float]], names: Sequence[str] | None = None
    ) -> GeneBounds:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        bounds : mapping gene name -> (lower, upper)
            As :meth:`to_dict` returns.
        names : sequence of str, optional
            The genes expected, in gene order (e.g. ``gene_names("ctc")``): each must be
            present, no other; default the mapping's genes in its order.
        """
        names = list(bounds) if names is None else list(names)
        missing = [n for n in names if n not in bounds]
        extra = [n for n in bounds if n not in names]
        if missing or extra:
            raise ValueError(f"bounds: missing genes {missing}, unknown genes {extra}")
        return cls(tuple(names), [bounds[n][0] for n in names], [bounds[n][1] for n in names])


def gene_bounds(
    controller: str = "nct",
    overrides: Mapping[str, Sequence[float]] | np.ndarray | GeneBounds | None = None,
    *,
    pilot_aware: bool = False,
) -> GeneBounds:
    """Bounds of the genes of a controller: the defaults, overlaid with user overrides.

    Parameters
    ----------
    controller : str
        A name of :data:`CONTROLLERS`.
    overrides : mapping, array (G, 2), GeneBounds or None
        A mapping ``{key: (lower, upper)}`` whose keys are gene names (``"kp3"``,
        ``"alpha1"``) or the group names of the per-axis kinds the controller has
        (``"kv"``, ``"kp"``, ``"ki"``, ``"gamma"``: all six axes); group keys apply first,
        gene keys after. An array (G, 2) of [lower, upper] rows replaces all.
        A GeneBounds is returned as is (after checking its controller).
    pilot_aware : bool
        Start from :func:`default_bounds` with the pilot-aware kv, kp (small gains).

    Returns
    -------
    GeneBounds

    Raises
    ------
    ValueError
        An unknown key, or bounds outside a gene's admissible range (naming the gene).
    """
    controller = check_controller(controller)
    names = gene_names(controller)
    if isinstance(overrides, GeneBounds):
        if overrides.names != names:
            raise ValueError(
                f"bounds: given for the genes {list(overrides.names)}, needed {controller!r}'s "
                f"{list(names)}"
            )
        return overrides
    table = default_bounds(controller, pilot_aware)
    lower = np.array([table[gene_kind(n)][0] for n in names])
    upper = np.array([table[gene_kind(n)][1] for n in names])
    if overrides is None:
        return GeneBounds(names, lower, upper)
    if not isinstance(overrides, Mapping):
        arr = np.asarray(overrides, dtype=float)
        if arr.shape != (len(names), 2):
            raise ValueError(f"bounds: expected shape ({len(names)}, 2), got {arr.shape}")
        return GeneBounds(names, arr[:, 0], arr[:, 1])
    groups = {gene_kind(n) for n in names if gene_kind(n) != n}
    unknown = [k for k in overrides if k not in groups and k not in names]
    if unknown:
        raise ValueError(f"bounds: unknown gene(s) {unknown} for {controller}; genes are {names}")
    ordered = [k for k in overrides if k in groups] + [k for k in overrides if k not in groups]
    for key in ordered:
        value = overrides[key]
        try:
            lo, hi = (float(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(
                f"gene {key!r}: bounds must be a pair (lower, upper), got {value!r}"
            ) from None
        for i, n in enumerate(names):
            if n == key or gene_kind(n) == key:
                lower[i], upper[i] = lo, hi
    return GeneBounds(names, lower, upper)


# --------------------------------------------------------------------------------------------
# The washout's parameters as genes (motion cueing, docs/cueing.md "Tuning the cueing")
# --------------------------------------------------------------------------------------------

CUEING_BOUNDS: dict[str, tuple[float, float]] = {
    "force_scale": (0.1, 1.0),
    "force_limit": (0.5, 5.0),
    "hp_frequency": (0.5, 10.0),
    "hp_damping": (0.5, 2.0),
    "hp_break": (0.1, 5.0),
    "tilt_frequency": (0.5, 10.0),
    "tilt_damping": (0.5, 2.0),
    "tilt_limit": (math.radians(1.0), math.radians(20.0)),
    "tilt_rate_limit": (math.radians(0.5), math.radians(6.0)),
    "tilt_servo_time": (0.02, 0.5),  # s; >= dt is checked against the problem's step
    "rate_scale": (0.1, 1.0),
    "rate_limit": (0.1, 1.0),
    "rot_frequency": (0.2, 5.0),
    "rot_damping": (0.5, 2.0),
}
"""Default search bounds per field of ClassicalWashout (lower, upper), in its units
(:data:`CUEING_UNITS`): around the defaults and the published starting values of docs/cueing.md
(scales 0.3-0.7, high-pass frequencies 2.5-5 rad/s, damping 0.7-1, break frequencies 0.2-2
rad/s), wide enough for a small and a large platform, and inside the validity bounds. The controller's genes, when tuned, take
:data:`hexapilot.genes.DEFAULT_BOUNDS`."""

CUEING_UNITS: dict[str, str] = {
    "force_scale": "-",
    "force_limit": "m/s^2",
    "hp_frequency": "rad/s",
    "hp_damping": "-",
    "hp_break": "rad/s",
    "tilt_frequency": "rad/s",
    "tilt_damping": "-",
    "tilt_limit": "rad",
    "tilt_rate_limit": "rad/s",
    "tilt_servo_time": "s",
    "rate_scale": "-",
    "rate_limit": "rad/s",
    "rot_frequency": "rad/s",
    "rot_damping": "-",
}
"""The unit of each field of ClassicalWashout, the unit its genes and reports are written in."""

_AXIS_SUFFIXES = ("_x", "_y", "_z", "_roll", "_pitch", "_yaw")


def washout_field(name: str) -> str:
    """The field of a washout parameter: ``"hp_frequency_z"`` -> ``"hp_frequency"``.

    Parameters
    ----------
    name : str
        A name of ``ClassicalWashout.parameter_names`` (a field name is returned as is).
    """
    for s in _AXIS_SUFFIXES:
        if name.endswith(s) and name[: -len(s)] in CUEING_BOUNDS:
            return name[: -len(s)]
    return name


def washout_unit(name: str) -> str:
    """The unit of a washout parameter or field (:data:`CUEING_UNITS`): ``"tilt_limit_pitch"``
    -> ``"rad"``; a name that is not a washout parameter (a controller gene) -> ``""``.

    Parameters
    ----------
    name : str
        A name of ``ClassicalWashout.parameter_names``, a field name, or a controller gene.
    """
    return CUEING_UNITS.get(washout_field(name), "")


@functools.lru_cache(maxsize=1)
def _washout_validity() -> dict[str, tuple[float, float, bool]]:
    """Per washout parameter: (lower, upper, lower_is_open) from ClassicalWashout.bounds."""
    out = {}
    for n, (lo, hi) in zip(_core.ClassicalWashout.parameter_names, _core.ClassicalWashout.bounds):
        out[n] = (float(lo), float(hi), not washout_field(n).endswith("_scale"))
    return out


def cueing_bounds(
    genes: Sequence[str] | None = None,
    overrides: Mapping[str, Sequence[float]] | None = None,
    controller: str | None = None,
) -> GeneBounds:
    """The search bounds of a cueing problem: :data:`CUEING_BOUNDS` overlaid with overrides.

    Parameters
    ----------
    genes : sequence of str, optional
        Washout parameters to tune (names of ``ClassicalWashout.parameter_names``, or field names
        such as ``"hp_frequency"`` for all its axes); default all 32.
    overrides : mapping, optional
        ``{name: (lower, upper)}``: a parameter, a field (all its axes), a controller gene
        (``"kp3"``) or gene kind (``"kv"``); fields and kinds apply first.
    controller : {"ctc", "nct"}, optional
        Append this controller's genes (tuned with the washout), with
        :data:`hexapilot.genes.DEFAULT_BOUNDS`.

    Raises
    ------
    ValueError
        An unknown name, or bounds outside a gene's documented range (naming the gene).
    """
    all_names = tuple(_core.ClassicalWashout.parameter_names)
    if genes is None:
        names = list(all_names)
    else:
        if isinstance(genes, str):
            genes = [genes]
        names = []
        for g in genes:
            expanded = [n for n in all_names if n == g or washout_field(n) == g]
            if not expanded:
                raise ValueError(
                    f"genes: {g!r} is not a washout parameter; parameters are {', '.join(all_names)}"
                )
            names += [n for n in expanded if n not in names]
    lower = [CUEING_BOUNDS[washout_field(n)][0] for n in names]
    upper = [CUEING_BOUNDS[washout_field(n)][1] for n in names]
    if controller is not None:
        cnames = gene_names(check_controller(controller))
        names += list(cnames)
        lower += [DEFAULT_BOUNDS[gene_kind(n)][0] for n in cnames]
        upper += [DEFAULT_BOUNDS[gene_kind(n)][1] for n in cnames]
    overrides = dict(overrides or {})
    groups = {washout_field(n) for n in names} | {gene_kind(n) for n in names}
    unknown = [k for k in overrides if k not in names and k not in groups]
    if unknown:
        raise ValueError(f"bounds: unknown gene(s) {unknown}; genes are {names}")
    ordered = [k for k in overrides if k not in names] + [k for k in overrides if k in names]
    for key in ordered:
        try:
            lo, hi = (float(v) for v in overrides[key])
        except (TypeError, ValueError):
            raise ValueError(
                f"gene {key!r}: bounds must be a pair (lower, upper), got {overrides[key]!r}"
            ) from None
        for i, n in enumerate(names):
            if n == key or washout_field(n) == key or gene_kind(n) == key:
                lower[i], upper[i] = lo, hi
    return GeneBounds(tuple(names), lower, upper)
