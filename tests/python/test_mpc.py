"""The model-predictive washout (mpc.hpp) from Python: its QP against an independent solver
(scipy's SLSQP), its parameters' errors, and cue() with it on the shipped manoeuvres."""

import json

import numpy as np
import pytest
from scipy.optimize import minimize

from hexapilot import _core
from hexapilot import cueing as cu

G = 9.81


def _instances(seed, count, workspace=True):
    """QPs of the MPC at random states: a random aircraft motion stepped through the washout."""
    rng = np.random.default_rng(seed)
    platform = _core.Platform.default()
    mpc = cu.MPCWashout(workspace_constraints=workspace)
    stepper = _core.MPCStepper(mpc, platform, 0.01, cu.DEFAULT_HEAD)
    stepper.reset([0.0, 0.0, G], [0.0, 0.0, 0.0])
    out = []
    f, w = np.array([0.0, 0.0, G]), np.zeros(3)
    for _ in range(count):
        # A random walk of the aircraft's motion, a few solves per instance.
        for _ in range(int(rng.integers(3, 12))):
            f = f + rng.normal(0.0, 0.6, 3) * np.array([1, 1, 0.5])
            f = np.clip(f - [0, 0, G], -4, 4) + [0, 0, G]
            w = np.clip(w + rng.normal(0.0, 0.05, 3), -0.4, 0.4)
            *_, status = stepper.step(f, w)
            assert status == "ok"
        out.append(stepper.last_qp())
    return out


def _scipy_solve(q, slacks):
    """SLSQP on the same QP. The legs' slacks (the last ``slacks`` variables, whose L1 weight of
    2e7 SLSQP cannot scale) are held at zero: the instances keep the workspace rows feasible, where
    the exact penalty makes them zero at the optimum (checked on ProxQP's solution)."""
    n = q["g"].size - slacks
    H, g, C, lo, up = q["H"][:n, :n], q["g"][:n], q["C"][:, :n], q["l"], q["u"]
    lb, ub = q["lb"][:n], q["ub"][:n]
    bounds = [(a, None if b >= 1e19 else b) for a, b in zip(lb, ub)]
    # Rows in units of their bound's width, so that SLSQP's tolerance means the same on each.
    cons = [
        {"type": "ineq", "fun": lambda z: C @ z - lo, "jac": lambda z: C},
        {"type": "ineq", "fun": lambda z: up - C @ z, "jac": lambda z: -C},
    ]
    res = minimize(
        lambda z: 0.5 * z @ H @ z + g @ z,
        np.zeros(g.size),
        jac=lambda z: H @ z + g,
        bounds=bounds,
        constraints=cons,
        method="SLSQP",
        options={"maxiter": 1000, "ftol": 1e-10},
    )
    assert res.success, res.message
    return np.concatenate([res.x, np.zeros(slacks)])


@pytest.mark.parametrize("workspace", [True, False])
def test_qp_matches_an_independent_solver_on_random_instances(workspace):
    slacks = 12 if workspace else 0
    for q in _instances(7 if workspace else 8, 6, workspace):
        z = q["z"]
        if slacks:
            assert np.max(np.abs(z[-slacks:])) < 1e-7  # the workspace rows hold without slack
        z_ref = _scipy_solve(q, slacks)

        def cost(x, q=q):
            return 0.5 * x @ q["H"] @ x + q["g"] @ x

        # The same optimum within the solvers' tolerances: the same cost, the same minimiser (the
        # Hessian is positive definite), ProxQP's feasible.
        # ProxQP's eps_abs is 1e-6 on its scaled problem: the costs agree to 2e-5 relative.
        scale = 1.0 + abs(cost(z_ref))
        assert cost(z) == pytest.approx(cost(z_ref), abs=2e-5 * scale)
        # The minimisers agree in the Hessian's norm (flat directions of the cost are loose in
        # either solver): 1/2 dz^T H dz is bounded by the cost gap at the optimum.
        dz = z - z_ref
        assert 0.5 * dz @ q["H"] @ dz < 4e-5 * scale
        cz = q["C"] @ z
        assert np.all(cz >= q["l"] - 1e-5) and np.all(cz <= q["u"] + 1e-5)
        assert np.all(z >= q["lb"] - 1e-7) and np.all(z <= q["ub"] + 1e-7)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"jerk_weight": -1.0}, "jerk_weight_x"),
        ({"perceived_weight": 0.0}, "perceived_weight"),
        ({"horizon_steps": 0}, "horizon_steps"),
        ({"horizon_steps": 200}, "horizon_steps"),
        ({"control_period": 0.0}, "control_period"),
        ({"prediction_step": 0.001}, "prediction_step"),
        ({"workspace_margin": 1.5}, "workspace_margin"),
        ({"tilt_rate_limit": -0.1}, "tilt_rate_limit"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(_core.ParameterError, match=f"mpc.{field}") as e:
        cu.MPCWashout(**kwargs)
    assert e.value.parameter.startswith(field.split("_x")[0])


def test_horizon_of_the_defaults_is_at_least_one_second():
    s = cu.MPCWashout().size
    assert s["horizon"] >= 1.0


def _surge(n=3000, dt=0.01):
    t = np.arange(n) * dt
    f = np.zeros((n, 3))
    f[:, 2] = G
    f[:, 0] = 2.0 * np.exp(-(((t - 8.0) / 2.0) ** 2)) + 1.0 * (t > 15)  # a push, then sustained
    w = np.zeros((n, 3))
    w[:, 1] = 0.1 * np.sin(0.8 * t) * (t < 10)
    return cu.AircraftMotion(t, f, w, source={"made": "test"})


def test_cue_takes_the_mpc_and_stays_inside_on_both_presets():
    motion = _surge()
    for name in _core.Platform.preset_names:
        platform = _core.Platform.preset(name)
        r = cu.cue(motion, washout=cu.MPCWashout(), platform=platform)
        assert r.status == "ok", r.message
        assert r.settings["washout_kind"] == "mpc"
        mpc = r.settings["mpc"]
        assert mpc["solver_failures"] == 0 and mpc["infeasible_starts"] == 0
        # The achieved poses close (a combined pose may pass one axis's pure-axis range).
        for u in r.u[:: max(1, r.u.shape[0] // 400)]:
            platform.inverse_kinematics(u)  # raises outside the workspace


@pytest.mark.parametrize("manoeuvre", sorted(cu.MANOEUVRES))
def test_small_workspace_holds_in_closed_loop_on_every_manoeuvre(manoeuvre):
    pytest.importorskip("jsbsim")
    motion = cu.fly("f16", manoeuvre, duration=6.0)
    r = cu.cue(motion, washout=cu.MPCWashout(), platform=_core.Platform.default())
    assert r.status == "ok", r.message
    # A failed solve gives the safe command and is counted: rare.
    mpc = r.settings["mpc"]
    assert mpc["solver_failures"] <= mpc["solves"] // 100
    for u in r.u[:: max(1, r.u.shape[0] // 400)]:
        _core.Platform.default().inverse_kinematics(u)  # raises outside the workspace


def test_cli_cue_runs_the_mpc(tmp_path, capsys):
    from hexapilot.cli import main

    t = np.arange(0, 3, 0.01)
    f = np.column_stack([0.8 * np.sin(2 * t), 0.3 * np.sin(t), G + 0.5 * np.sin(3 * t)])
    w = np.column_stack([0.05 * np.sin(t), 0.03 * np.sin(2 * t), 0 * t])
    csv = cu.AircraftMotion(t, f, w).to_csv(tmp_path / "m.csv")
    out = tmp_path / "run"
    args = ["cue", "--csv", str(csv), "--out", str(out), "--no-animation", "--washout", "mpc"]
    code = main([*args, "--set", "horizon_steps=12"])
    assert code == 0, capsys.readouterr()
    meta = json.loads((out / "metrics.json").read_text())
    assert meta["status"] == "ok"
    assert main([*args, "--overwrite", "--set", "hp_frequency_x=5"]) == 2  # not an MPC parameter
