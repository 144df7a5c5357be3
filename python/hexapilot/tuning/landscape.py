"""A 2-D slice of the cost landscape over one axis' (k_p, k_v), the other genes fixed."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from hexapilot.genes import GeneBounds, gene_bounds
from hexapilot.tuning.controller import TuningProblem

__all__ = ["CostLandscape", "cost_landscape"]


@dataclasses.dataclass
class CostLandscape:
    """A 2-D slice of the cost over (k_p, k_v) of one axis, the other genes fixed.

    Attributes
    ----------
    axis : int
        0..5 (x, y, z, theta, phi, psi).
    kp : ndarray (n_kp,)
        k_p values [1/s^2] (columns).
    kv : ndarray (n_kv,)
        k_v values [1/s] (rows).
    cost : ndarray (n_kv, n_kp)
        cost[i, j] at (kv[i], kp[j]); inf where the run failed.
    base_genes : ndarray (G,)
    """

    axis: int
    kp: np.ndarray
    kv: np.ndarray
    cost: np.ndarray
    base_genes: np.ndarray

    def minimum(self) -> tuple[float, float, float]:
        """(kp, kv, cost) at the smallest cost of the grid."""
        i, j = np.unravel_index(np.argmin(self.cost), self.cost.shape)
        return float(self.kp[j]), float(self.kv[i]), float(self.cost[i, j])

    def near_minimum(self, tolerance: float = 0.01) -> float:
        """Fraction of the grid whose cost is within ``tolerance`` (relative) of the minimum:
        close to 1 means the cost leaves these gains nearly undetermined.

        Parameters
        ----------
        tolerance : float
            Relative tolerance on the cost.
        """
        c_min = np.min(self.cost)
        return float(np.mean(self.cost <= c_min * (1.0 + tolerance)))


def cost_landscape(
    evaluate: TuningProblem | Callable[[np.ndarray], np.ndarray],
    base_genes: Sequence[float],
    axis: int = 2,
    kp: Sequence[float] | None = None,
    kv: Sequence[float] | None = None,
    *,
    n: int = 21,
    bounds: GeneBounds | None = None,
) -> CostLandscape:
    """Cost over a grid of (k_p, k_v) of one axis, every other gene at ``base_genes``.

    All grid points are evaluated in one batch call. For the plot, see the CLI/plots module.

    Parameters
    ----------
    evaluate : TuningProblem or callable genes (N, G) -> costs (N,)
        The cost.
    base_genes : array (G,)
        The other genes (gene order); G = 12 (CTC) or 16 (NCT).
    axis : int
        0..5: x, y, z, theta, phi, psi (the genes kv<axis+1>, kp<axis+1>).
    kp, kv : arrays, optional
        Grid values; default ``n`` log-spaced values over the bounds (the problem's, or
        ``bounds``, or :data:`~hexapilot.genes.DEFAULT_BOUNDS`).
    n : int
        Grid size per direction when kp/kv are not given.
    bounds : GeneBounds, optional
        The grid's range when kp/kv are not given.

    Returns
    -------
    CostLandscape

    Notes
    -----
    What the slice shows for Eq. 39. Path 1 starts at rest while z_d' = 0.1 pi m/s, so the
    z axis starts with a velocity error v0 = 0.314 m/s; with the model equal to the plant the
    closed loop is e'' + kv e' + kp e = 0 (Eq. 28). Then int |e''| dt >= |e'(end) - e'(0)|
    = v0, with near-equality for any heavily damped response; and since e(t) = (v0 / w)
    f(w t; zeta) with w = sqrt(kp) and zeta = kv / (2 sqrt(kp)), F = v0 int |f''| depends on
    zeta alone, not on the bandwidth w. Measured (CTC, path 1, z axis, the other genes at
    Table III's): along zeta = 1, F stays within 0.384..0.420 m/s while kv goes from 10 to
    250 (kp from 25 to 15625) and the RMS error falls from 6.95 mm to 0.05 mm; F falls with
    zeta (0.56 at zeta = 0.5, 0.41 at 1, 0.35 at 2), and its minimum over kv in [10, 250],
    kp in [50, 1e4] is the corner kv = 250, kp = 50 (F = 0.302). So Eq. 39 fixes the damping
    and leaves the gains' scale nearly undetermined (what the GA returns is then set by the
    bounds and by discretisation): the composite cost (:func:`composite_cost`) fixes it.
    :meth:`CostLandscape.near_minimum` measures the flatness.
    """
    base = np.asarray(base_genes, dtype=float).reshape(-1)
    if not 0 <= int(axis) <= 5:
        raise ValueError(f"axis: expected 0..5, got {axis}")
    axis = int(axis)
    if bounds is None:
        if isinstance(evaluate, TuningProblem):
            bounds = evaluate.bounds
        else:
            bounds = gene_bounds("ctc" if len(base) == 12 else "nct")
    fn = evaluate.evaluate if isinstance(evaluate, TuningProblem) else evaluate
    i_kv, i_kp = 2 * axis, 2 * axis + 1
    if kp is None:
        kp = np.geomspace(bounds.lower[i_kp], bounds.upper[i_kp], n)
    if kv is None:
        kv = np.geomspace(bounds.lower[i_kv], bounds.upper[i_kv], n)
    kp, kv = np.asarray(kp, dtype=float), np.asarray(kv, dtype=float)
    grid_kv, grid_kp = np.meshgrid(kv, kp, indexing="ij")
    genes = np.tile(base, (grid_kv.size, 1))
    genes[:, i_kv] = grid_kv.ravel()
    genes[:, i_kp] = grid_kp.ravel()
    cost = np.asarray(fn(genes), dtype=float).reshape(grid_kv.shape)
    return CostLandscape(axis, kp, kv, np.where(np.isfinite(cost), cost, np.inf), base)


# --------------------------------------------------------------------------------------------
# Pilot in the loop: delay margins of tuned gains
# --------------------------------------------------------------------------------------------
