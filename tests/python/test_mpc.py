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
    platform = _core.Platform.preset("prototype")
    mpc = cu.MPCWashout(workspace_constraints=workspace)
    stepper = _core.MPCStepper(mpc, platform, 0.01, cu.DEFAULT_HEAD)
    stepper.reset([0.0, 0.0, G], [0.0, 0.0, 0.0])
    out = []
    f, w = np.array([0.0, 0.0, G]), np.zeros(3)
    while len(out) < count:
        # A random walk of the aircraft's motion, a few solves per instance.
        for _ in range(int(rng.integers(3, 12))):
            f = f + rng.normal(0.0, 0.6, 3) * np.array([1, 1, 0.5])
            f = np.clip(f - [0, 0, G], -4, 4) + [0, 0, G]
            w = np.clip(w + rng.normal(0.0, 0.05, 3), -0.4, 0.4)
            *_, status = stepper.step(f, w)
            assert status in ("ok", "solver_failed"), status
        # A solve ProxQP gave up on (the iteration limit; the safe command follows, counted) is no
        # optimum to compare: the instance is the next solved one. Such solves stay rare.
        if status == "ok":
            out.append(stepper.last_qp())
    counters = stepper.counters
    assert counters["solver_failures"] <= counters["solves"] // 20, counters
    return out


def _scipy_solve(q, slacks):
    """SLSQP on the same QP. The legs' slacks (the last ``slacks`` variables, whose L1 weight of
    2e7 SLSQP cannot scale) are held at zero: the instances keep the workspace rows feasible, where
    the exact penalty makes them zero at the optimum (checked on ProxQP's solution)."""
    n = q["g"].size - slacks
    H, g, C, lo, up = q["H"][:n, :n], q["g"][:n], q["C"][:, :n], q["l"], q["u"]
    lb, ub = q["lb"][:n], q["ub"][:n]
    bounds = [(a, None if b >= 1e19 else b) for a, b in zip(lb, ub)]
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
    # Status 8 ("positive directional derivative for linesearch"): SLSQP stopped where its line
    # search cannot improve in floating point, i.e. at its optimum to round-off (seen since the
    # presets' new prototype); accepted only when that point is feasible, and the caller still
    # compares the cost and the minimiser with ProxQP's.
    assert res.success or res.status == 8, res.message
    cz = C @ res.x
    assert np.all(cz >= lo - 1e-5) and np.all(cz <= up + 1e-5), "SLSQP's point is infeasible"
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
    r = cu.cue(motion, washout=cu.MPCWashout(), platform=_core.Platform.preset("prototype"))
    assert r.status == "ok", r.message
    # A failed solve gives the safe command and is counted: rare.
    mpc = r.settings["mpc"]
    assert mpc["solver_failures"] <= mpc["solves"] // 100
    for u in r.u[:: max(1, r.u.shape[0] // 400)]:
        _core.Platform.preset("prototype").inverse_kinematics(u)  # raises outside the workspace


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


# --- One code path: the MPC as the pipeline's washout --------------------------------------------


def test_the_pipeline_stepped_by_hand_with_the_mpc_is_cue():
    """cue() with an MPCWashout is the pipeline's run; pushing the samples one at a time from
    Python gives the same series (streaming equals batch, the MPC inside)."""
    motion = _surge(n=400)
    platform = _core.Platform.preset("prototype")
    r = cu.cue(motion, washout=cu.MPCWashout(), platform=platform)
    _, f, w = motion.resample(1e-3)
    p = cu.Pipeline(platform, cu.MPCWashout(), dt=1e-3)
    p.reset(f[0], w[0])
    out = []
    for k in range(1, len(f)):
        out += p.push(f[k], w[k])
    out += p.finish()
    assert len(out) == r.t.size
    np.testing.assert_array_equal(np.array([s["u"] for s in out]), r.u)
    np.testing.assert_array_equal(np.array([s["u_d"] for s in out]), r.u_d)
    assert p.metrics.cost == r.metrics.cost
    assert p.mpc_counters["solves"] == r.settings["mpc"]["solves"] == -(-len(f) // 10)


def _step(t_step=1.0, n=3001, dt=1e-3, push=1.5):
    t = np.arange(n) * dt
    f = np.tile([0.0, 0.0, G], (n, 1))
    f[t >= t_step, 0] += push
    return cu.AircraftMotion(t, f, np.zeros((n, 3)), source={"made": "step"})


def test_lookahead_sees_the_recorded_future_and_the_held_mpc_does_not():
    """A surge step at t = 1 s: with the recorded future the platform moves before it (the
    horizon is longer than the time to the step); with the future held constant it cannot."""
    motion = _step()
    platform = _core.Platform.preset("full_scale")
    held = cu.cue(motion, washout=cu.MPCWashout(), platform=platform)
    ahead = cu.cue(motion, washout=cu.MPCWashout(lookahead=True), platform=platform)
    assert held.ok and ahead.ok
    before = held.t < 0.99
    home = platform.home_pose
    assert np.abs(held.u_d[before] - home).max() < 1e-9  # trim: nothing to do before the step
    assert np.abs(ahead.u_d[before, 0] - home[0]).max() > 1e-3  # already moving [m]
    # knowing the step, the perceived error is smaller
    assert ahead.metrics.cost < held.metrics.cost
    assert ahead.settings["washout"]["lookahead"] == 1.0


def test_transport_delay_and_omct_take_the_mpc():
    from hexapilot.cueing.omct import omct_point, point_samples

    platform = _core.Platform.preset("full_scale")
    mpc = cu.MPCWashout()
    d = cu.transport_delay(platform, mpc, duration=1.5)
    assert d.settings["washout_kind"] == "mpc"
    for a in d.axes:
        assert a.status in ("ok", "no_response"), a
        if a.status == "ok":
            # the platform follows the plan after it is made: never before the step, and the
            # held future cannot lead it
            assert 0.0 <= a.command_delay <= a.delay < 0.3
    # the OMCT's default step divides the control period; a point runs and is followed
    step = point_samples(2.5, None, 1.0, 10.0, 2, mpc.control_period)[0]
    assert mpc.control_period / step == pytest.approx(round(mpc.control_period / step))
    pt = omct_point("surge", 2.5, platform=platform, washout=mpc, settle_time=2.0, fit_periods=1)
    assert pt.status in ("ok", "tilt_rate_limited") and np.isfinite(pt.gain), pt
    with pytest.raises(ValueError, match="control_period"):
        cu.cue(_step(n=200), washout=mpc, platform=platform, dt=3e-3)


def test_mpc_goals_follow_the_stated_criteria():
    from hexapilot.studies.cue_all import mpc_goals

    def m(cost, used, errors, status="ok"):
        return {
            "cost": cost,
            "workspace_used": used,
            "rms_error_per_channel": errors,
            "status": status,
        }

    big, small = [0.9] * 6, [0.4] * 6
    tuned = m(1.0, 0.3, big)
    g = mpc_goals(tuned, m(0.6, 0.7, big), m(0.5, 0.7, big))
    assert (g["cost"], g["cost_lookahead"], g["range"], g["workspace"]) == ("yes",) * 4
    assert g["cost_ratio"] == pytest.approx(0.6)
    g = mpc_goals(tuned, m(0.61, 0.69, small), m(0.7, 0.5, big, "workspace"))
    assert (g["cost"], g["cost_lookahead"], g["range"], g["workspace"]) == ("no", "no", "yes", "no")
    g = mpc_goals(tuned, m(float("inf"), 0.69, [0.4] * 5 + [0.5], "workspace"), m(0.1, 1, big))
    assert (g["cost"], g["range"], g["workspace"]) == ("no", "no", "no")


def test_cue_all_with_the_mpc_writes_the_comparison(tmp_path, capsys):
    """`cue-all --mpc` with a tiny GA: the four washouts, the goals and the table."""
    pytest.importorskip("jsbsim")
    from hexapilot.cli import main

    out = tmp_path / "all"
    argv = ["cue-all", "--out", str(out), "--quick", "--no-progress", "--no-plots", "--mpc"]
    argv += ["--platform", "full_scale", "--manoeuvres", "f16/doublet", "--duration", "2"]
    argv += ["--population", "2", "--generations", "0"]
    assert main(argv) == 0, capsys.readouterr()
    (row,) = json.loads((out / "cue_all.json").read_text())["rows"]
    # the MPC columns are cue()'s, run again here on the recorded motion
    motion = cu.AircraftMotion.from_csv(next((out / "motions").iterdir()))
    platform = _core.Platform.preset("full_scale")
    for key, ahead in (("mpc", False), ("mpc_lookahead", True)):
        r = cu.cue(motion, washout=cu.MPCWashout(lookahead=ahead), platform=platform, dt=0.002)
        assert row[key]["cost"] == pytest.approx(r.metrics.cost, rel=1e-12)
        assert row[key]["status"] == r.status
    g = row["goals"]
    assert g["cost"] == ("yes" if row["mpc"]["cost"] <= 0.6 * row["tuned"]["cost"] else "no")
    text = (out / "REPORT.md").read_text()
    assert "| classical default | classical tuned | MPC | MPC look-ahead |" in text
    assert "| f16/doublet | full_scale |" in text
    lines = (out / "cue_all_mpc.csv").read_text().splitlines()
    assert [ln.split(",")[2] for ln in lines if ln.startswith("f16/doublet")] == [
        "default",
        "tuned",
        "mpc",
        "mpc_lookahead",
    ]
