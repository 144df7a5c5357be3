"""The C++ cueing pipeline against the NumPy chain of tests/reference/cueing_reference.py, on every
shipped manoeuvre (flown with JSBSim) and synthetic motions, on both platform presets; stepping a
sample at a time from Python against one call over the series; the measured-platform source; bad
input and runs the platform cannot follow.

Tolerances. Every series of a CueingResult equals the reference's to 1e-12 relative to the
series' largest magnitude (its infinity norm over samples and columns: the loop couples the
columns, so a column that barely moves, a longitudinal manoeuvre's sway, carries the round-off of
the whole vector), that magnitude taken as at least 1e-3 in SI units (a series below a
millimetre, a milliradian or a millimetre per second squared throughout, such as the angular
velocity of a pure heave, is round-off itself: it is held to 1e-15 absolute) and, for the
platform's acceleration, at least 1 m/s^2 (FLOORS: kp times the pose's round-off), and every metric to
1e-12 relative (the workspace shares also to 1e-15 absolute: an axis the run does not move uses
1e-17 of its range, round-off again). The two routes round differently: the
reference's washout runs in plain Python floats (libm's sin and cos, Cramer's rule, no fused
multiply-adds) where the core uses its sin and cos series, LU and FMA, and its head motion in
NumPy's order; both feed the same closed loop, so the differences are round-off grown by the
loop's and the filters' conditioning (measured: at most 3.4e-13 of a series' scale, 1.2e-13 of a
metric). Three quantities are compared otherwise, and why:
- rms_error: also to 1e-14 thresholds absolute. In a channel the manoeuvre does not drive (a
  doublet's sway) the perceived error is round-off itself, some 1e-5 thresholds, and its relative
  difference reaches 1e-12.
- correlation: to 1e-11 absolute. It is a statistic of the deviations from the mean; the
  platform's perceived heave deviates from its trim K g by a thousandth of it (737 turn), so the
  series' round-off relative to K g is a thousand times larger relative to the deviations
  (measured 1.3e-12). The streaming accumulator itself equals the two-pass formula on the same
  series to 3e-16.
- false_cue_time: a count of samples times dt, exactly (a cue within round-off of its threshold
  would flip a sample; none does on these motions).
"""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import hexapilot as hp
from hexapilot import _core
from hexapilot import cueing as cu
from hexapilot.cueing.pipeline import Pipeline

_REF = Path(__file__).resolve().parents[1] / "reference" / "cueing_reference.py"
_spec = importlib.util.spec_from_file_location("cueing_reference", _REF)
ref = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("cueing_reference", ref)
_spec.loader.exec_module(ref)

DT = 1e-3
PRESETS = ("prototype", "full_scale")
SERIES = (
    "t",
    "u",
    "u_dot",
    "u_ddot",
    "u_d",
    "u_d_dot",
    "u_d_ddot",
    "tau",
    "aircraft_force",
    "aircraft_rate",
    "platform_force",
    "platform_rate",
    "perceived_aircraft_force",
    "perceived_aircraft_rate",
    "perceived_platform_force",
    "perceived_platform_rate",
    "tilt",
    "tilt_rate",
    "tilt_target",
)
REL = 1e-12
FLOOR = 1e-3  # SI units: the smallest series magnitude the relative tolerance is taken of
# The platform's acceleration is the loop's answer to its pose error, kp (900 /s^2) times the
# pose's round-off (an ulp of the 0.2-0.5 m heave, 5e-17 m): some 1e-13 m/s^2 whatever the
# acceleration's own size, so its scale is taken as at least 1 m/s^2 (measured: 1.2e-13 m/s^2 on
# the turns, whose largest acceleration is 0.06 m/s^2; 1.9e-12 of that).
FLOORS = {"u_ddot": 1.0}
RMS_ABS = 1e-14  # thresholds
CORRELATION_ABS = 1e-11


def assert_equal_to_reference(r, expected, label=""):
    """Every series and metric of the CueingResult r against the reference's dict."""
    assert r.status == expected["status"], label
    assert r.failed_axis == expected["failed_axis"], label
    assert r.message == expected["message"], label
    for name in SERIES:
        a, b = np.asarray(getattr(r, name)), np.asarray(expected[name])
        assert a.shape == b.shape, (label, name, a.shape, b.shape)
        if b.size == 0:
            continue
        scale, err = max(np.max(np.abs(b)), FLOORS.get(name, FLOOR)), np.max(np.abs(a - b))
        assert err <= REL * scale, (label, name, err / scale)
    np.testing.assert_array_equal(r.ranges, expected["ranges"])
    m, e = r.metrics, expected["metrics"]
    np.testing.assert_allclose(m.rms_error, e["rms_error"], rtol=REL, atol=RMS_ABS, err_msg=label)
    # Shares of the range as the series: an axis the run does not move is at round-off (1e-17).
    np.testing.assert_allclose(m.workspace_used, e["workspace_used"], rtol=REL, atol=REL * FLOOR)
    np.testing.assert_allclose(m.peak_torque, e["peak_torque"], rtol=REL, atol=0, err_msg=label)
    np.testing.assert_array_equal(m.false_cue_time, e["false_cue_time"], err_msg=label)
    np.testing.assert_array_equal(
        np.isnan(m.correlation), np.isnan(e["correlation"]), err_msg=label
    )
    np.testing.assert_allclose(m.correlation, e["correlation"], rtol=0, atol=CORRELATION_ABS)
    assert m.duration == e["duration"], label
    if math.isinf(e["cost"]):
        assert math.isinf(m.cost), label
    else:
        assert m.cost == pytest.approx(e["cost"], rel=REL, abs=0), label


def reference_of(motion, platform, washout=None, controller=None, dt=DT, **kw):
    washout = cu.default_washout(platform) if washout is None else washout
    controller = cu.default_controller(platform) if controller is None else controller
    _, f, w = motion.resample(dt)
    return ref.cue_reference(platform, washout, controller, f, w, dt, **kw)


@pytest.fixture(scope="module")
def platforms():
    return {n: hp.Platform.preset(n) for n in PRESETS}


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """Every shipped manoeuvre, flown once with JSBSim (in a scratch folder)."""
    import os

    folder = tmp_path_factory.mktemp("fly")
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        return {f"{a}/{m}": cu.fly(a, m) for a in sorted(cu.AIRCRAFT) for m in cu.MANOEUVRES}
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("preset", PRESETS)
def test_every_shipped_manoeuvre_equals_the_reference(preset, platforms, flown):
    p = platforms[preset]
    ranges = ref.workspace_ranges(p)
    np.testing.assert_array_equal(cu.workspace_ranges(p), ranges)
    for name, motion in flown.items():
        r = cu.cue(motion, platform=p, ranges=ranges)
        assert_equal_to_reference(r, reference_of(motion, p, ranges=ranges), f"{preset} {name}: ")


def _synthetic(kind, duration=3.0):
    t = np.arange(0.0, duration + 1e-9, 0.01)
    f = np.zeros((t.size, 3))
    f[:, 2] = 9.81
    w = np.zeros((t.size, 3))
    if kind == "mixed":  # every channel, smooth, with a trim tilt
        f[:, 0] = 0.4 + 1.2 * np.sin(1.3 * t) * (1 - np.cos(0.9 * t))
        f[:, 1] = 0.8 * np.sin(2.1 * t)
        f[:, 2] += 1.5 * np.sin(0.7 * t) ** 2
        w[:, 0] = 0.15 * np.sin(1.7 * t)
        w[:, 1] = -0.1 * np.sin(0.6 * t) * np.cos(2.2 * t)
        w[:, 2] = 0.08 * np.sin(1.1 * t)
    elif kind == "steps":  # limits: the force limit, the tilt limit and the tilt-rate limit
        f[:, 0] = np.where(t > 0.5, 6.0, 0.0)
        f[:, 1] = np.where((t > 1.0) & (t < 2.0), -4.0, 0.0)
        w[:, 2] = np.where(t > 1.5, 0.9, 0.0)
    elif kind == "heave_step":  # 0.6 g of sustained extra heave
        f[:, 2] += np.where(t > 0.3, 6.0, 0.0)
    return cu.AircraftMotion(t, f, w, source={"file": f"{kind}.csv"})


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("kind", ["mixed", "steps"])
@pytest.mark.parametrize("hold", [True, False])
def test_synthetic_motions_equal_the_reference(preset, kind, hold, platforms):
    p = platforms[preset]
    m = _synthetic(kind)
    r = cu.cue(m, platform=p, hold=hold)
    assert r.ok, r.message
    assert_equal_to_reference(r, reference_of(m, p, hold=hold), f"{preset} {kind} hold={hold}: ")


@pytest.mark.parametrize("preset", PRESETS)
def test_a_run_the_platform_cannot_follow_equals_the_reference(preset, platforms):
    p = platforms[preset]
    m = _synthetic("heave_step")
    w = cu.ClassicalWashout(force_scale=1.0, force_limit=5.0, hp_frequency=0.5, hp_break=0.1)
    r = cu.cue(m, washout=w, platform=p)
    assert r.status in ("workspace", "error_bound") and r.failed_axis == "z (heave)", r.message
    assert "ran out" in r.message and math.isinf(r.metrics.cost)
    assert_equal_to_reference(r, reference_of(m, p, washout=w), f"{preset} failing: ")
    # A torque limit the platform sags under: the run ends with its status too.
    weak = cu.cue(
        _synthetic("mixed"), platform=p, torque_limit=0.05 if preset == "prototype" else 5.0
    )
    assert weak.status != "ok"
    expected = reference_of(
        _synthetic("mixed"), p, torque_limit=0.05 if preset == "prototype" else 5.0
    )
    assert_equal_to_reference(weak, expected, f"{preset} torque-limited: ")


def _stream(p, f, w, pop_late=False):
    """Push the samples one at a time; the outputs as series."""
    p.reset(f[0], w[0])
    out = []
    for k in range(1, len(f)):
        out += p.push(f[k], w[k])
        if p.ended:
            break
    if not p.ended:
        out += p.finish()
    return out


@pytest.mark.parametrize("hold", [True, False])
def test_stepping_sample_by_sample_equals_one_call(hold, platforms):
    p = platforms["prototype"]
    _, f, w = _synthetic("mixed", duration=2.0).resample(DT)
    batch = Pipeline(p, dt=DT, hold=hold).run(f, w)
    stepper = Pipeline(p, dt=DT, hold=hold)
    assert stepper.latency == (1 if hold else 2)
    rows = _stream(stepper, f, w)
    assert [s["k"] for s in rows] == list(range(len(f)))
    for name in SERIES:
        np.testing.assert_array_equal(np.array([s[name] for s in rows]), batch[name], err_msg=name)
    assert stepper.metrics.cost == batch["metrics"]["cost"]
    np.testing.assert_array_equal(stepper.metrics.rms_error, batch["metrics"]["rms_error"])
    # A push completes the sample `latency` before it: sample k comes out with sample k + latency.
    again = Pipeline(p, dt=DT, hold=hold)
    again.reset(f[0], w[0])
    for k in range(1, 6):
        done = again.push(f[k], w[k])
        assert [s["k"] for s in done] == ([k - again.latency] if k >= again.latency else [])


def test_stepping_a_failing_run_equals_one_call(platforms):
    p = platforms["prototype"]
    _, f, w = _synthetic("heave_step").resample(DT)
    wash = cu.ClassicalWashout(force_scale=1.0, force_limit=5.0, hp_frequency=0.5, hp_break=0.1)
    batch = Pipeline(p, washout=wash, dt=DT).run(f, w)
    stepper = Pipeline(p, washout=wash, dt=DT)
    rows = _stream(stepper, f, w)
    assert stepper.status == batch["status"] != "ok"
    assert stepper.failed_axis == "z (heave)" and stepper.message == batch["message"]
    np.testing.assert_array_equal(np.array([s["u"] for s in rows]), batch["u"])
    assert math.isinf(stepper.metrics.cost)
    with pytest.raises(ValueError, match="ended"):
        stepper.push(f[0], w[0])


def test_a_non_finite_sample_is_refused_naming_it_and_changes_nothing(platforms):
    p = platforms["prototype"]
    _, f, w = _synthetic("mixed", duration=1.0).resample(DT)
    clean = Pipeline(p, dt=DT).run(f, w)
    s = Pipeline(p, dt=DT)
    s.reset(f[0], w[0])
    rows = []
    for k in range(1, len(f)):
        if k == 300:
            bad = f[k].copy()
            bad[1] = np.nan
            with pytest.raises(ValueError, match="sample 300 has a non-finite entry"):
                s.push(bad, w[k])
            with pytest.raises(ValueError, match="sample 300"):
                s.push(f[k], [0.0, np.inf, 0.0])
        rows += s.push(f[k], w[k])
    rows += s.finish()
    np.testing.assert_array_equal(np.array([r["u"] for r in rows]), clean["u"])
    np.testing.assert_array_equal(
        np.array([r["perceived_platform_force"] for r in rows]), clean["perceived_platform_force"]
    )
    with pytest.raises(ValueError, match="non-finite entry at sample 7"):
        f2 = f.copy()
        f2[7, 0] = np.inf
        Pipeline(p, dt=DT).run(f2, w)
    with pytest.raises(ValueError, match="before reset"):
        Pipeline(p, dt=DT).push(f[0], w[0])


def test_invalid_parameters_are_refused_naming_the_field(platforms):
    p = platforms["prototype"]
    wash = cu.ClassicalWashout()
    wash.tilt_servo_time = 0.01
    with pytest.raises(ValueError, match="tilt_servo_time must be >= dt"):
        Pipeline(p, washout=wash, dt=0.02)
    with pytest.raises(ValueError, match="dt must be > 0"):
        Pipeline(p, dt=-1e-3)
    with pytest.raises(ValueError, match="head must be a finite"):
        Pipeline(p, head=[0.0, np.nan, 0.2])
    bad = cu.workspace_ranges(p)
    bad[3, 0] = 0.1
    with pytest.raises(ValueError, match=r"ranges\[3\] \(theta \(pitch\)\)"):
        Pipeline(p, ranges=bad)
    with pytest.raises(ValueError, match="torque_limit must be > 0"):
        Pipeline(p, torque_limit=-1.0)
    with pytest.raises(ValueError, match="source must be"):
        Pipeline(p, source="hardware")


def test_a_measured_platform_is_scored_as_the_simulated_one(platforms):
    """The measured source given the simulated run's own states gives the same perception and
    metrics, and the controller's torque at those states (hold: the loop's own torque)."""
    p = platforms["full_scale"]
    _, f, w = _synthetic("mixed", duration=2.0).resample(DT)
    sim = Pipeline(p, dt=DT).run(f, w)
    meas = Pipeline(p, dt=DT, source="measured")
    meas.reset(f[0], w[0])
    rows = []
    for k in range(1, len(f)):
        j = k - 1  # the sample this push completes
        rows += meas.push_measured(f[k], w[k], sim["u"][j], sim["u_dot"][j], sim["u_ddot"][j])
    rows += meas.finish(sim["u"][-1], sim["u_dot"][-1], sim["u_ddot"][-1])
    for name in ("u_d", "platform_force", "perceived_platform_force", "perceived_platform_rate"):
        np.testing.assert_array_equal(np.array([s[name] for s in rows]), sim[name], err_msg=name)
    tau = np.array([s["tau"] for s in rows])
    np.testing.assert_allclose(tau, sim["tau"], rtol=0, atol=1e-9 * np.abs(sim["tau"]).max())
    assert meas.metrics.cost == pytest.approx(sim["metrics"]["cost"], rel=1e-12)
    with pytest.raises(ValueError, match="source"):
        meas.push(f[0], w[0])

    # From crank angles: forward kinematics gives the pose back, the crank Jacobian the rate.
    cranks = Pipeline(p, dt=DT, source="measured")
    cranks.reset(f[0], w[0])
    rows = []
    for k in range(1, 400):
        j = k - 1
        u, ud = sim["u"][j], sim["u_dot"][j]
        beta = p.inverse_kinematics(u)[6:12]
        h = 1e-6  # the crank rates of the pose's rate, by a central difference of the IK
        beta_dot = (
            p.inverse_kinematics(u + h * ud)[6:12] - p.inverse_kinematics(u - h * ud)[6:12]
        ) / (2 * h)
        rows += cranks.push_cranks(f[k], w[k], beta, beta_dot)
    np.testing.assert_allclose(np.array([s["u"] for s in rows]), sim["u"][:399], atol=1e-12)
    np.testing.assert_allclose(np.array([s["u_dot"] for s in rows]), sim["u_dot"][:399], atol=1e-7)
    assert cranks.status == "ok"


def test_the_batch_of_cueing_runs_equals_cue(platforms):
    """CueingProblem's C++ batch (threads, lanes and the scalar loop) against cue() run by run."""
    from hexapilot.tuning.cueing import CueingProblem

    p = platforms["prototype"]
    ms = {"mixed": _synthetic("mixed", 2.0), "steps": _synthetic("steps", 2.0)}
    genes = ["hp_frequency", "force_scale_x", "tilt_frequency", "rot_frequency_roll"]
    rng = np.random.default_rng(5)
    base = CueingProblem(ms, genes=genes, platform=p, dt=2e-3, threads=2)
    g = np.vstack([base.default_genes(), rng.uniform(base.bounds.lower, base.bounds.upper, (5, 6))])
    lanes = base.evaluate_per_motion(g)
    scalar = CueingProblem(ms, genes=genes, platform=p, dt=2e-3, threads=1, lanes=0)
    np.testing.assert_allclose(scalar.evaluate_per_motion(g), lanes, rtol=1e-12)
    for i, gi in enumerate(g):
        for j, m in enumerate(ms.values()):
            r = cu.cue(m, washout=base.washout_for(gi), platform=p, dt=2e-3)
            assert lanes[i, j] == pytest.approx(r.metrics.cost, rel=1e-12)
    assert _core.simd_info()["lane_width"] in (2, 4, 8)


@pytest.mark.parametrize("hold", [True, False])
def test_every_lane_width_of_the_cueing_batch_equals_cue(hold, platforms):
    """Each lane width this CPU runs, with and without hold (the loop reading the next reference
    at the step's end), against cue() run by run: the lanes' head motion takes the step's own
    rotation and their score keeps only the cost's terms, so only round-off may differ."""
    from hexapilot.tuning.cueing import CueingProblem

    p = platforms["prototype"]
    ms = {"mixed": _synthetic("mixed", 1.0)}
    genes = ["hp_frequency", "tilt_frequency"]
    rng = np.random.default_rng(9)
    widths = _core.simd_info()["lane_widths"]
    first = CueingProblem(
        ms, genes=genes, platform=p, dt=2e-3, hold=hold, threads=1, lanes=widths[0]
    )
    g = np.vstack(
        [first.default_genes(), rng.uniform(first.bounds.lower, first.bounds.upper, (4, 4))]
    )
    expected = [
        cu.cue(
            ms["mixed"], washout=first.washout_for(gi), platform=p, dt=2e-3, hold=hold
        ).metrics.cost
        for gi in g
    ]
    assert np.isfinite(expected).all()
    for w in widths:
        problem = CueingProblem(ms, genes=genes, platform=p, dt=2e-3, hold=hold, threads=1, lanes=w)
        np.testing.assert_allclose(problem.evaluate_per_motion(g)[:, 0], expected, rtol=1e-12)
