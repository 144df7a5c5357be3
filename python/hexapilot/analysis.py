"""Linear analysis of the controller with the pilot in the loop.

With the controller's model equal to the plant, computed torque makes every task axis the
linear loop ``e_ddot + H_e (k_v e_dot + k_p e) = 0`` (Eq. 28 with the pilot block of Eq. 44),
``H_e(s) = exp(-T s) / (t_lag s + 1)``. Its open loop is

    L(s) = exp(-T s) (k_v s + k_p) / (s^2 (t_lag s + 1)),

whose gain |L(j w)| falls monotonically, so there is exactly one crossover w_c, found from
``t_lag^2 x^3 + x^2 - k_v^2 x - k_p^2 = 0`` with x = w_c^2. The phase margin is
``PM = atan(k_v w_c / k_p) - atan(t_lag w_c) - T w_c`` and the delay margin, the extra delay the
loop tolerates on top of T, is ``PM / w_c``. For NCT the small-error gains
``k_p delta1^(alpha1-1)`` and ``k_v delta2^(alpha2-1)`` are the ones that matter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hexapilot import _core
from hexapilot.genes import check_controller, gene_names

__all__ = ["DelayMargin", "delay_margin", "effective_gains", "linearized_gains"]


@dataclass
class DelayMargin:
    """Per-axis stability margins of the linearised loop with the pilot.

    Attributes
    ----------
    crossover : ndarray (6,)
        Gain-crossover frequency w_c [rad/s].
    phase_margin : ndarray (6,)
        [rad]; negative means unstable.
    delay_margin : ndarray (6,)
        Extra transport delay tolerated on top of the pilot's T [s]; negative: already unstable.
    stable : ndarray (6,) of bool
    delay, lag : float
        The pilot's T and t_lag used [s].
    """

    crossover: np.ndarray
    phase_margin: np.ndarray
    delay_margin: np.ndarray
    stable: np.ndarray
    delay: float
    lag: float

    @property
    def worst(self) -> float:
        """The smallest delay margin over the axes [s]."""
        return float(np.min(self.delay_margin))

    @property
    def max_total_delay(self) -> np.ndarray:
        """The largest total delay T + margin each axis survives [s]."""
        return self.delay + self.delay_margin

    def as_dict(self) -> dict:
        return {
            "delay": self.delay,
            "lag": self.lag,
            "crossover_rad_s": self.crossover.tolist(),
            "phase_margin_deg": np.degrees(self.phase_margin).tolist(),
            "delay_margin_s": self.delay_margin.tolist(),
            "stable": self.stable.tolist(),
        }


def linearized_gains(genes: Sequence[float], controller: str) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis linear gains (kp (6,) [1/s^2], kv (6,) [1/s]) of a gene vector.

    CTC: the genes themselves. NCT: its gains near zero error (|e| <= delta1,
    |e'| <= delta2, Eqs. 30-31), where it is linear: kp delta1^(alpha1 - 1) and
    kv delta2^(alpha2 - 1); that is the regime a stability margin is about. An augmented
    controller (:data:`hexapilot.genes.AUGMENTED`): its outer loop's (CTC's or NCT's); the
    augmentation (integral action, adaptation) is not in the linearisation.

    Parameters
    ----------
    genes : array_like, shape (G,)
        G = 12 (CTC) or 16 (NCT) or an augmented controller's count, gene order of
        :func:`hexapilot.genes.gene_names`.
    controller : str
        The controller (:data:`hexapilot.genes.CONTROLLERS`).
    """
    controller = check_controller(controller)
    g = np.asarray(genes, dtype=float).reshape(-1)
    names = gene_names(controller)
    if len(g) != len(names):
        raise ValueError(f"genes: {controller} has {len(names)}, got {len(g)}")
    genes_of = dict(zip(names, g))
    kv = np.array([genes_of[f"kv{n}"] for n in range(1, 7)])
    kp = np.array([genes_of[f"kp{n}"] for n in range(1, 7)])
    if "delta1" in genes_of:  # NCT's shape genes (nct, integral_nct)
        kp *= genes_of["delta1"] ** (genes_of["alpha1"] - 1.0)
        kv *= genes_of["delta2"] ** (genes_of["alpha2"] - 1.0)
    return kp, kv


def effective_gains(controller) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kv) that govern small errors: CTC's own; NCT's k delta^(alpha - 1) below the thresholds.

    Parameters
    ----------
    controller : CTC or NCT
        The controller (:func:`linearized_gains` of its genes).
    """
    return linearized_gains(controller.genes, controller.kind)


def _crossover(kp: float, kv: float, lag: float) -> float:
    # |L(jw)| = 1  <=>  lag^2 x^3 + x^2 - kv^2 x - kp^2 = 0, x = w^2 (one positive root).
    roots = (
        np.roots([lag * lag, 1.0, -kv * kv, -kp * kp])
        if lag > 0
        else np.roots([1.0, -kv * kv, -kp * kp])
    )
    x = max(r.real for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r)) and r.real > 0)
    return float(np.sqrt(x))


def delay_margin(kp, kv=None, pilot: _core.Pilot | None = None) -> DelayMargin:
    """Delay margin, phase margin and crossover per axis of ``e'' + H_e (kv e' + kp e) = 0``.

    Parameters
    ----------
    kp : array_like (6,) or float, or a CTC/NCT controller
        Proportional gains [1/s^2]; a controller gives its (small-error) gains and ``kv``
        must then be omitted.
    kv : array_like (6,) or float
        Derivative gains [1/s].
    pilot : Pilot, optional
        The pilot block; None means no delay and no lag.

    Returns
    -------
    DelayMargin
    """
    if isinstance(kp, _core.Controller):
        if kv is not None:
            raise ValueError("give either a controller or (kp, kv), not both")
        kp, kv = effective_gains(kp)
    if kv is None:
        raise ValueError("kv is required with numeric kp")
    kp = np.broadcast_to(np.asarray(kp, dtype=float), (6,)).copy()
    kv = np.broadcast_to(np.asarray(kv, dtype=float), (6,)).copy()
    for name, k in (("kp", kp), ("kv", kv)):
        if not np.all(np.isfinite(k)) or np.any(k <= 0):
            raise ValueError(f"{name} must be finite and > 0, got {k.tolist()}")
    T = 0.0 if pilot is None else float(pilot.delay)
    lag = 0.0 if pilot is None else float(pilot.lag)
    wc = np.array([_crossover(p, v, lag) for p, v in zip(kp, kv)])
    pm = np.arctan2(kv * wc, kp) - np.arctan(lag * wc) - T * wc
    return DelayMargin(
        crossover=wc, phase_margin=pm, delay_margin=pm / wc, stable=pm > 0, delay=T, lag=lag
    )
