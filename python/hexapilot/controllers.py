"""The controllers: CTC (Eq. 27) and NCT (Eqs. 30-32), built from gains or gene vectors.

Both are the C++ ``_core.Controller`` with its own model of the mechanism; the gene order is
that of :func:`hexapilot.genes.gene_names`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hexapilot import _core
from hexapilot._core import Platform
from hexapilot.genes import check_controller, gene_names

__all__ = ["CTC", "NCT", "controller_from_genes"]


class CTC(_core.Controller):
    """Computed-torque controller (Eq. 27) with its own model of the mechanism.

    ``tau = Bbar^-1 (Mbar (u_ddot_d + Kv e_dot + Kp e) + hbar)``, with Mbar, hbar, Bbar those of
    ``model`` at the measured state (the model may differ from the plant: robustness tests).

    Parameters
    ----------
    model : Platform
        The controller's model (copied).
    kv, kp : array_like, shape (6,)
        Derivative [1/s] and proportional [1/s^2] gains per task axis, all > 0.
    """

    def __init__(self, model: Platform, kv: Sequence[float], kp: Sequence[float]) -> None:
        super().__init__(model, "ctc", kv, kp)

    @classmethod
    def from_genes(cls, model: Platform, genes: Sequence[float]) -> CTC:
        """From the 12 genes (kv1, kp1, ..., kv6, kp6) of docs/mechanism.md.

        Parameters
        ----------
        model : Platform
            The controller's model (copied).
        genes : array_like, shape (12,)
            kv [1/s] and kp [1/s^2] per axis, interleaved.
        """
        g = _genes(genes, "ctc")
        return cls(model, g[0:12:2], g[1:12:2])

    def __repr__(self) -> str:
        return f"CTC(kv={np.round(self.kv, 4).tolist()}, kp={np.round(self.kp, 4).tolist()})"


class NCT(_core.Controller):
    """Nonlinear-PD computed-torque controller (Eqs. 30-32).

    The CTC law with per-axis gains ``k_p(e) = k_p |e|^(alpha1-1)`` for ``|e| > delta1`` and
    ``k_p delta1^(alpha1-1)`` otherwise; ``k_v(e_dot)`` likewise with ``alpha2``, ``delta2``.

    Parameters
    ----------
    model : Platform
        The controller's model (copied).
    kv, kp : array_like, shape (6,)
        Gains per task axis, > 0.
    alpha1 : float
        Position exponent in [0.5, 1].
    alpha2 : float
        Velocity exponent in [1, 1.5].
    delta1, delta2 : float
        Thresholds (> 0) below which the gains are constant [m or rad, and per second].
    """

    def __init__(self, model, kv, kp, alpha1, alpha2, delta1, delta2) -> None:
        super().__init__(model, "nct", kv, kp, alpha1, alpha2, delta1, delta2)

    @classmethod
    def from_genes(cls, model: Platform, genes: Sequence[float]) -> NCT:
        """From the 16 genes (kv1, kp1, ..., kv6, kp6, alpha1, alpha2, delta1, delta2).

        Parameters
        ----------
        model : Platform
            The controller's model (copied).
        genes : array_like, shape (16,)
            CTC's 12 genes, then alpha1, alpha2 (-), delta1 (m, rad), delta2 (m/s, rad/s).
        """
        g = _genes(genes, "nct")
        return cls(model, g[0:12:2], g[1:12:2], *g[12:16])

    def __repr__(self) -> str:
        return (
            f"NCT(kv={np.round(self.kv, 4).tolist()}, kp={np.round(self.kp, 4).tolist()}, "
            f"alpha1={self.alpha1:g}, alpha2={self.alpha2:g}, delta1={self.delta1:g}, delta2={self.delta2:g})"
        )


def _genes(genes, controller: str) -> np.ndarray:
    g = np.asarray(genes, dtype=float)
    n = len(gene_names(controller))
    if g.shape != (n,):
        raise ValueError(f"{controller.upper()} genes must have shape ({n},), got {g.shape}")
    return g


def _augmented(kind: str, model: Platform, g: np.ndarray):
    """An augmented controller (:mod:`hexapilot.adaptive`) from its genes, the augmentation's
    other parameters at the core's defaults (as :func:`hexapilot.simulate_batch` builds it)."""
    from hexapilot import adaptive

    kv, kp = g[0:12:2], g[1:12:2]
    if kind == "integral_ctc":
        return adaptive.IntegralCTC(model, kv, kp, ki=g[12:18])
    if kind == "integral_nct":
        return adaptive.IntegralNCT(model, kv, kp, *g[12:16], ki=g[16:22])
    if kind == "adaptive_ctc":
        return adaptive.AdaptiveCTC(model, kv, kp, *g[12:15])
    return adaptive.NeuroFuzzy(model, kv, kp, gamma=g[12:18])


def controller_from_genes(kind: str, model: Platform, genes: Sequence[float]):
    """A controller from its gene vector: :class:`CTC`, :class:`NCT` or an augmented one.

    Parameters
    ----------
    kind : str
        A name of :data:`hexapilot.genes.CONTROLLERS`: "ctc", "nct", or "integral_ctc",
        "integral_nct", "adaptive_ctc", "neuro_fuzzy" (their augmentation's non-gene
        parameters at the core's defaults, as in :func:`hexapilot.simulate_batch`).
    model : Platform
        The controller's model (copied).
    genes : array_like, shape (G,)
        G = len(gene_names(kind)) (12 for CTC, 16 for NCT), gene order of
        :func:`hexapilot.genes.gene_names`.

    Raises
    ------
    ValueError
        A wrong number of genes, or genes the controller rejects (naming the field).
    """
    kind = check_controller(kind)
    kinds = {"ctc": CTC, "nct": NCT}
    if kind in kinds:
        return kinds[kind].from_genes(model, genes)
    return _augmented(kind, model, _genes(genes, kind))
