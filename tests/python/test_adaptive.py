"""The augmented controllers through the Python API (the laws' claims are in tests/cpp/test_adaptive.cpp)."""

from __future__ import annotations

import numpy as np
import pytest

import hexapilot as hp
from hexapilot.paper import TABLE_III_CTC as PAPER_CTC

KV = np.array(PAPER_CTC["path1"][0::2])
KP = np.array(PAPER_CTC["path1"][1::2])


@pytest.fixture(scope="module")
def model():
    return hp.Platform()


def heavy(mass):
    p = hp.Platform()
    p.platform_mass = mass
    p.platform_inertia = np.asarray(p.platform_inertia) * mass / 1.5
    return p


def test_estimates_series_and_kinds(model):
    traj = hp.trajectory("path1")
    cases = [
        (hp.CTC(model, KV, KP), "ctc", 0),
        (hp.IntegralCTC(model, KV, KP), "integral_ctc", 6),
        (hp.IntegralNCT(model, KV, KP, 0.91, 1.46, 0.03, 0.3), "integral_nct", 6),
        (hp.AdaptiveCTC(model, KV, KP), "adaptive_ctc", 10),
        (hp.NeuroFuzzy(model, KV, KP), "neuro_fuzzy", 6),
    ]
    for c, kind, k in cases:
        res = hp.simulate(heavy(3.0), c, traj, t_span=0.2)
        assert res.ok and c.kind == kind
        assert res.estimates.shape == (res.t.size, k)
        assert len(hp.gene_names(kind)) == c.genes.size
    # theta_hat starts at the model's parameters and moves towards the heavier plant.
    res = hp.simulate(heavy(3.0), hp.AdaptiveCTC(model, KV, KP), traj, t_span=1.0)
    np.testing.assert_array_equal(res.estimates[0], hp.adaptive.payload_parameters(model))
    assert 1.5 < hp.adaptive.mass_estimate(res)[-1] <= 3.2


def test_batch_matches_single_runs(model):
    # Gene rows = outer-loop genes then the augmentation's; the batch runs the same law.
    traj = hp.trajectory("path1")
    plant = heavy(5.0)
    for c in (
        hp.AdaptiveCTC(model, KV, KP, rate_mass=10.0),
        hp.IntegralCTC(model, KV, KP, ki=[3000.0] * 6),
        hp.NeuroFuzzy(model, KV, KP, gamma=[500.0] * 6),
    ):
        single = hp.simulate(plant, c, traj, t_span=1.0)
        costs = hp.simulate_batch(
            plant,
            model,
            c.kind,
            traj,
            np.stack([c.genes, c.genes]),
            t_span=1.0,
            threads=2,
        )
        np.testing.assert_allclose(costs, single.cost, rtol=1e-12)
    assert list(hp.gene_names("adaptive_ctc")[12:]) == [
        "rate_mass",
        "rate_first_moment",
        "rate_inertia",
    ]
    assert len(hp.adaptive.adaptation_gene_bounds("neuro_fuzzy")) == 6


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda m: hp.AdaptiveCTC(m, KV, KP, rate_mass=-1.0), "rate_mass must be >= 0"),
        (
            lambda m: hp.AdaptiveCTC(m, KV, KP, mass_max=1.0),
            "excludes the model's own m",
        ),
        (
            lambda m: hp.AdaptiveCTC(m, [60.0] * 6, [1000.0] * 6),
            "kv1\\^2 = 3600 must be >= 4 kp1",
        ),
        (
            lambda m: hp.NeuroFuzzy(m, KV, KP, lambda_=[30, 30, 0, 30, 30, 30]),
            "lambda3 must be > 0",
        ),
        (lambda m: hp.NeuroFuzzy(m, KV, KP, width=0.0), "width"),
        (lambda m: hp.NeuroFuzzy(m, KV, KP, gamma=[-1.0] * 6), "gamma1 must be >= 0"),
        (
            lambda m: hp.IntegralCTC(m, KV, KP, ki=[1e9] * 6),
            "ki1 = 1e\\+09 must be below kv kp",
        ),
    ],
)
def test_bad_input_names_the_field(model, make, match):
    with pytest.raises(ValueError, match=match):
        make(model)


def test_batch_bad_gene_names_row(model):
    genes = np.array([list(PAPER_CTC["path1"]) + [1.0, -0.5, 0.1]])
    with pytest.raises(ValueError, match=r"genes\[0\]: rate_first_moment must be >= 0"):
        hp.simulate_batch(model, model, "adaptive_ctc", hp.trajectory("path1"), genes, t_span=0.1)


def test_the_regressor_binding_shapes_order_and_errors(model):
    """The regressor's physics (Y theta reproduces the reduced dynamics, linear in the payload,
    Lagrange's equations of the rigid body) is proven on the core (tests/cpp/test_adaptive.cpp).
    Through the binding: Y is (6, 10) in the order of payload_parameters (10,) and
    payload_parameter_names, so that Y (theta1 - theta2) is the difference of two payloads'
    task forces at one state; a pose outside the workspace and a wrong shape are named."""
    u = np.asarray(model.home_pose) + [0.01, -0.02, 0.01, 0.05, -0.03, 0.1]
    v = np.array([0.1, -0.2, 0.3, 0.5, -0.4, 0.2])
    a = np.array([1.0, -2.0, 0.5, 3.0, 1.0, -1.0])
    p2 = heavy(4.0)
    p2.platform_com = np.array([0.02, -0.01, 0.03])
    Y = hp._core.payload_regressor(model, u, v, a)
    theta = hp.adaptive.payload_parameters(model)
    assert Y.shape == (6, 10) and theta.shape == (10,)
    assert len(hp._core.payload_parameter_names()) == 10
    d1, d2 = model.reduced_dynamics(u, v), p2.reduced_dynamics(u, v)

    def f(d):
        return d[0] @ a + d[1]

    dtheta = theta - hp.adaptive.payload_parameters(p2)
    np.testing.assert_allclose(Y @ dtheta, f(d1) - f(d2), atol=1e-10)
    with pytest.raises(hp.WorkspaceError, match="u is outside the workspace"):
        hp._core.payload_regressor(model, u + [0, 0, 0.3, 0, 0, 0], v, a)
    with pytest.raises(ValueError):
        hp._core.payload_regressor(model, u[:5], v, a)


def test_lyapunov_function_does_not_grow(model):
    # V = s^T Mbar s / 2 + theta_tilde^T P^-1 theta_tilde / 2 (docs/adaptive.md), Mbar the
    # plant's, theta the plant's parameters: non-increasing up to the Mbar_dot term and the
    # sample-and-hold (a 5 % margin), and path 1 drives it down to the unexcited parameters' part.
    from hexapilot.studies.payload import payload_plant

    c = hp.AdaptiveCTC(model, KV, KP)
    ad = c.adaptation
    P = np.array(
        [ad.rate_mass]
        + [ad.rate_first_moment] * 3
        + [ad.rate_inertia * f for f in (1, 0.5, 0.5, 1, 0.5, 1)]
    )
    lam = KV / 2 - np.sqrt(np.maximum(KV**2 / 4 - KP, 0.0))
    for mass, path in ((5.0, "path1"), (1.5, "step")):
        plant = payload_plant(model, mass)
        theta = hp.adaptive.payload_parameters(plant)
        res = hp.simulate(plant, c, hp.trajectory(path))
        ks = range(0, res.t.size, 10)
        s = res.e_dot + lam * res.e
        Vs = np.array(
            [0.5 * s[k] @ plant.reduced_dynamics(res.u[k], res.u_dot[k])[0] @ s[k] for k in ks]
        )
        Vt = 0.5 * np.sum((res.estimates[::10] - theta) ** 2 / P, axis=1)
        V = Vs + Vt
        assert V.max() <= 1.05 * V[0], (path, V.max() / V[0])
        # The excited parameter (the mass) converges; what is left is the inertia's error.
        unexcited = 0.5 * np.sum(((res.estimates[0] - theta) ** 2 / P)[4:])
        assert V[-1] < unexcited + 0.02 * V[0], path


def test_one_evaluation_is_ctc_in_the_initial_state(model):
    # ctrl.torque uses z = 0, theta_hat = the model's, phi = 0: the CTC law exactly.
    u = np.asarray(model.home_pose) + [0.01, 0.0, 0.02, 0.03, -0.02, 0.01]
    args = (u, [0.1, 0, -0.2, 0.3, 0, 0.1], u + 0.001, [0.0] * 6, [0.5, 0, 1.0, 0, 0, 0])
    tau = hp.CTC(model, KV, KP).torque(*args)
    for c in (
        hp.AdaptiveCTC(model, KV, KP),
        hp.NeuroFuzzy(model, KV, KP),
        hp.IntegralCTC(model, KV, KP),
    ):
        np.testing.assert_allclose(c.torque(*args), tau, rtol=1e-12, atol=1e-12)


def _fuzzy_compensation_exact(res, ad, digits=40):
    """The neuro-fuzzy compensation f (n, 6) recomputed from a run's seen errors in decimal
    arithmetic: Gaussian memberships exp(-((x - c_j) / sigma)^2 / 2) taken as they are (no shift),
    product rules normalised by their sum, phi updated by Euler and clipped (docs/adaptive.md)."""
    from decimal import Decimal, localcontext

    n = int(ad.memberships)
    with localcontext() as ctx:
        ctx.prec = digits
        D = Decimal
        out = np.zeros((res.t.size, 6))
        for i in range(6):

            def memberships(x, r):
                spacing = 2 * D(float(r)) / (n - 1)
                sigma = D(float(ad.width)) * spacing
                return [
                    (-(((D(float(x)) - (-D(float(r)) + j * spacing)) / sigma) ** 2) / 2).exp()
                    for j in range(n)
                ]

            phi = [[D(0)] * n for _ in range(n)]
            limit = D(float(ad.compensation_limit))
            rate = D(float(res.dt)) * D(float(ad.gamma[i]))
            for k in range(res.t.size):
                y, yd = res.e_pilot[k, i], res.e_pilot_dot[k, i]
                mu, nu = memberships(y, ad.error_range[i]), memberships(yd, ad.rate_range[i])
                norm = sum(mu) * sum(nu)
                xi = [[mu[j] * nu[m] / norm for m in range(n)] for j in range(n)]
                out[k, i] = float(sum(xi[j][m] * phi[j][m] for j in range(n) for m in range(n)))
                s = D(float(yd)) + D(float(ad.lambda_[i])) * D(float(y))
                for j in range(n):
                    for m in range(n):
                        phi[j][m] = max(-limit, min(limit, phi[j][m] + rate * s * xi[j][m]))
        return out


@pytest.mark.parametrize("width", [0.02, 0.005, 0.4])
def test_narrow_memberships_against_exact_arithmetic(model, width):
    # Sets far narrower than their spacing: the farther memberships lie below the smallest
    # double (exp(-1250) at width 0.02), yet the normalised strengths must be the exact ones.
    c = hp.NeuroFuzzy(model, KV, KP, width=width, gamma=[4000.0] * 6)
    res = hp.simulate(heavy(3.0), c, hp.trajectory("path1"), t_span=0.08)
    assert res.ok, res.message
    exact = _fuzzy_compensation_exact(res, c.adaptation)
    assert np.abs(exact).max() > 1e-3  # the compensator has learned something to compare
    np.testing.assert_allclose(res.estimates, exact, rtol=1e-9, atol=1e-12 * np.abs(exact).max())
