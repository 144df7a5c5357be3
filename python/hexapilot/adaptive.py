"""Controllers for unknown payloads: integral action, adaptive computed torque, neuro-fuzzy.

Each is a :class:`hexapilot._core.Controller` with an augmentation (``_core.Adaptation``) run by
the C++ core, so :func:`hexapilot.simulate` and :func:`hexapilot.simulate_batch` take them like
:class:`hexapilot.CTC`. The run's :attr:`SimulationResult.estimates` holds the augmentation's
state at every sample. The laws, their Lyapunov arguments and the citations are in
docs/adaptive.md; the defaults below are the core's (``_core.Adaptation()``), read at import.

- :class:`IntegralCTC`, :class:`IntegralNCT`: ``a = u_ddot_d + Kv e_dot + Kp e + Ki int e dt``.
- :class:`AdaptiveCTC`: ``Bbar tau = Y(u, u_dot, a) theta_hat + (legs' part)``,
  ``theta_hat_dot = P Y^T s``, ``s = e_dot + Lambda e`` with ``Kv = Lambda + Ks``,
  ``Kp = Ks Lambda``; theta = [m, m c, I] of the platform and payload (10,), projected on a
  box and onto positive definite inertia.
- :class:`NeuroFuzzy`: ``a += f``, per axis a Takagi-Sugeno fuzzy system of (e, e_dot) with
  Gaussian memberships and consequents ``phi_dot = gamma s xi`` (Wang 1994).

Batch runs: ``hp.simulate_batch(plant, model, "adaptive_ctc", traj, genes)`` with gene rows
``[kv1, kp1, ..., kv6, kp6, *augmentation genes]`` (:func:`hexapilot.gene_names`); the
augmentation's other parameters are the core defaults there.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hexapilot import _core
from hexapilot._core import Platform

__all__ = [
    "AdaptiveCTC",
    "IntegralCTC",
    "IntegralNCT",
    "NeuroFuzzy",
    "adaptation_gene_bounds",
    "mass_estimate",
    "payload_parameters",
]

_D = _core.Adaptation()  # the core's defaults: one place
payload_parameters = _core.payload_parameters
adaptation_gene_bounds = _core.adaptation_gene_bounds


def _adaptation(kind: str, **fields) -> _core.Adaptation:
    ad = _core.Adaptation(kind)
    for k, v in fields.items():
        if v is not None:
            setattr(ad, k, v)
    return ad


def _count(value, name: str) -> int:
    """A whole number (not a bool, not 2.9), else TypeError naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be a whole number, got {type(value).__name__} {value!r}")
    return int(value)


class _Augmented(_core.Controller):
    def __repr__(self) -> str:
        return f"{type(self).__name__}(genes={np.round(self.genes, 4).tolist()})"

    @property
    def estimate_names(self) -> list:
        """Names of the columns of :attr:`SimulationResult.estimates`."""
        k = self.adaptation.kind
        if k == "adaptive":
            return list(_core.payload_parameter_names())
        prefix = {"integral": "z", "neuro_fuzzy": "f"}[k]
        return [f"{prefix}{i + 1}" for i in range(6)]


class IntegralCTC(_Augmented):
    """CTC with a PID outer loop (integral action), Eq. 27 with ``a += Ki z``, ``z = int e dt``.

    Parameters
    ----------
    model : Platform
        The controller's model (copied).
    kv, kp : array_like, shape (6,)
        As in :class:`hexapilot.CTC` [1/s, 1/s^2].
    ki : array_like, shape (6,)
        Integral gains [1/s^3], ``0 <= ki < kv kp`` per axis (Hurwitz). Default ``_D.ki``
        (4000 on every axis: the third pole at -10 /s with kv 60, kp 900).

    Notes
    -----
    ``z`` is updated at each sample by Euler from the error the controller saw (no anti-windup);
    ``res.estimates`` is ``z`` (n, 6) [m s, rad s].
    """

    def __init__(
        self,
        model: Platform,
        kv: Sequence[float],
        kp: Sequence[float],
        ki: Sequence[float] = tuple(_D.ki),
    ):
        super().__init__(model, "ctc", kv, kp, 1.0, 1.0, 1.0, 1.0, _adaptation("integral", ki=ki))


class IntegralNCT(_Augmented):
    """NCT (Eqs. 30-32) with integral action ``a += Ki z``, ``z = int e dt``.

    Parameters
    ----------
    model : Platform
        The controller's model (copied).
    kv, kp : array_like, shape (6,)
        Gains per task axis, > 0.
    alpha1, alpha2, delta1, delta2 : float
        NCT's exponents and thresholds, as in :class:`hexapilot.NCT`.
    ki : array_like, shape (6,)
        Integral gains [1/s^3], ``0 <= ki < kv kp`` with NCT's small-error gains (below
        delta). Default 4000 on every axis.
    """

    def __init__(
        self,
        model,
        kv,
        kp,
        alpha1,
        alpha2,
        delta1,
        delta2,
        ki: Sequence[float] = tuple(_D.ki),
    ):
        super().__init__(
            model,
            "nct",
            kv,
            kp,
            alpha1,
            alpha2,
            delta1,
            delta2,
            _adaptation("integral", ki=ki),
        )


class AdaptiveCTC(_Augmented):
    """Adaptive computed torque: CTC whose platform-and-payload parameters adapt on-line.

    ``Bbar tau = Mbar_hat a + hbar_hat = Y(u, u_dot, a) theta_hat + (legs' known part)`` with
    ``a = u_ddot_d + Kv e_dot + Kp e`` and ``theta_hat_dot = P Y^T s``, ``s = e_dot + Lambda e``,
    Lambda the slower root of ``x^2 - kv x + kp`` per axis (docs/adaptive.md: the law, its
    Lyapunov function ``V = s^T Mbar s / 2 + theta_tilde^T P^-1 theta_tilde / 2``, the
    projection). theta_hat starts at the model's parameters.

    Parameters
    ----------
    model : Platform
        The controller's model (copied); its platform parameters are theta_hat(0).
    kv, kp : array_like, shape (6,)
        CTC gains [1/s, 1/s^2]; the law needs ``kv**2 >= 4 kp`` per axis (real Lambda). The
        paper's Table III gains are critically damped.
    rate_mass : float
        P's mass entry [kg s^2/m^2], >= 0. Default 20.
    rate_first_moment : float
        P's entries for m c [kg s^2], >= 0. Default 0.5.
    rate_inertia : float
        P's entries for the inertia's diagonal [kg m^2 s^2] (off-diagonal: half), >= 0.
        Default 0.05.
    mass_min, mass_max : float
        Box of the mass estimate [kg], ``0 < mass_min < mass_max``. Defaults 0.1, 30.
    payload_radius : float
        The payload lies within this distance of the body origin [m]: bounds
        ``|m c_i| <= mass_max r``, ``I_ii in [0, mass_max r^2]``, ``|I_ij| <= mass_max r^2 / 2``.
        Default 0.5. The box must contain the model's own theta.
    inertia_floor : float
        Smallest eigenvalue of the inertia estimate [kg m^2], > 0. Default 1e-6.

    Notes
    -----
    theta_hat is updated at each sample (Euler over dt, then projected) and held over the step.
    ``res.estimates`` (n, 10) is theta_hat = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy,
    I_yz, I_zz] [kg, kg m, kg m^2] (body frame, inertia about the body origin).
    """

    def __init__(
        self,
        model: Platform,
        kv: Sequence[float],
        kp: Sequence[float],
        rate_mass: float = _D.rate_mass,
        rate_first_moment: float = _D.rate_first_moment,
        rate_inertia: float = _D.rate_inertia,
        mass_min: float = _D.mass_min,
        mass_max: float = _D.mass_max,
        payload_radius: float = _D.payload_radius,
        inertia_floor: float = _D.inertia_floor,
    ):
        ad = _adaptation(
            "adaptive",
            rate_mass=rate_mass,
            rate_first_moment=rate_first_moment,
            rate_inertia=rate_inertia,
            mass_min=mass_min,
            mass_max=mass_max,
            payload_radius=payload_radius,
            inertia_floor=inertia_floor,
        )
        super().__init__(model, "ctc", kv, kp, 1.0, 1.0, 1.0, 1.0, ad)


class NeuroFuzzy(_Augmented):
    """CTC on the nominal model plus an adaptive Takagi-Sugeno fuzzy compensator (Wang 1994).

    Per axis i, ``a_i += f_i = xi_i(e_i, e_dot_i)^T phi_i`` with ``memberships**2`` rules
    (Gaussian sets on e_i and on e_dot_i, product inference, normalised strengths xi_i) and
    zero-order consequents adapted by ``phi_i_dot = gamma_i s_i xi_i``,
    ``s_i = e_dot_i + lambda_i e_i``, clipped to ``+-compensation_limit``. Our reading of the
    paper's ref. 26 (whose structure is not given): see docs/adaptive.md.

    Parameters
    ----------
    model : Platform
        The controller's (nominal) model (copied).
    kv, kp : array_like, shape (6,)
        CTC gains [1/s, 1/s^2].
    gamma : array_like, shape (6,)
        Adaptation rates [1/s^2], >= 0. Default 2000 on every axis.
    lambda_ : array_like, shape (6,)
        The composite error's Lambda [1/s], > 0. Default 30 on every axis (kv / 2 of the
        default CTC gains: the double root of critically damped gains).
    memberships : int
        Gaussian sets per input, 2..7. Default 5.
    width : float
        Standard deviation of each Gaussian / spacing of the centres, > 0. Default 1.
    error_range, rate_range : array_like, shape (6,)
        The centres span ``[-range, range]`` of e [m, rad] and e_dot [m/s, rad/s], > 0.
        Defaults 0.01 m / 0.05 rad and 0.1 m/s / 0.5 rad/s.
    compensation_limit : float
        Bound of each consequent [m/s^2 or rad/s^2], > 0. Default 100.

    Notes
    -----
    phi is updated at each sample (Euler over dt) and held over the step. ``res.estimates``
    (n, 6) is the compensation f [m/s^2, rad/s^2].
    """

    def __init__(
        self,
        model: Platform,
        kv: Sequence[float],
        kp: Sequence[float],
        gamma: Sequence[float] = tuple(_D.gamma),
        lambda_: Sequence[float] = tuple(_D.lambda_),
        memberships: int = _D.memberships,
        width: float = _D.width,
        error_range: Sequence[float] = tuple(_D.error_range),
        rate_range: Sequence[float] = tuple(_D.rate_range),
        compensation_limit: float = _D.compensation_limit,
    ):
        ad = _adaptation(
            "neuro_fuzzy",
            gamma=gamma,
            lambda_=lambda_,
            memberships=_count(memberships, "memberships"),
            width=width,
            error_range=error_range,
            rate_range=rate_range,
            compensation_limit=compensation_limit,
        )
        super().__init__(model, "ctc", kv, kp, 1.0, 1.0, 1.0, 1.0, ad)


def mass_estimate(res) -> np.ndarray:
    """The mass estimate m_hat(t) (n,) [kg] of an :class:`AdaptiveCTC` run.

    Parameters
    ----------
    res : SimulationResult
        A run of an :class:`AdaptiveCTC` (its ``estimates`` have 10 columns).
    """
    if res.estimates.shape[1] != 10:
        raise ValueError("mass_estimate needs an AdaptiveCTC run (estimates of shape (n, 10))")
    return res.estimates[:, 0]
