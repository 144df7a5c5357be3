"""The cueing chain on JSBSim aircraft (the [aircraft] extra, part of [test]): trim, frames,
recording, and an end-to-end run that stays in the workspace. Short runs only."""

import numpy as np
import pytest

from hexapilot import cueing as cu

pytest.importorskip("jsbsim")
G = 9.81


@pytest.mark.parametrize("aircraft", sorted(cu.AIRCRAFT))
def test_trimmed_aircraft_feels_about_g_up_in_the_pilot_frame(aircraft, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    m = cu.fly(aircraft, "doublet", duration=0.5)
    f0 = m.specific_force[:30].mean(axis=0)  # before the doublet starts at 1 s
    # Level, unaccelerated: (0, 0, +g) up to the small x component of the angle of attack.
    assert abs(f0[0]) < 1.0 and abs(f0[1]) < 0.05 and f0[2] == pytest.approx(G, abs=0.15)
    assert np.abs(m.angular_velocity[:30]).max() < 1e-3
    assert m.t[1] - m.t[0] == pytest.approx(1 / 120)
    assert m.source["aircraft"] == aircraft and "a-pilot-x-ft_sec2" in m.source["properties"]
    assert list(tmp_path.iterdir()) == []  # JSBSim wrote no output file


def test_doublet_pitches_and_turn_banks_with_the_right_signs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    d = cu.fly("737", "doublet", duration=2.5)
    # Elevator trailing edge down first (nose down): body q < 0, i.e. pilot's pitch rate > 0
    # (+y is left), and the pilot gets light in the seat (f_z below g).
    k = (d.t > 1.0) & (d.t < 2.0)
    assert d.angular_velocity[k, 1].max() > 0.005
    assert d.specific_force[k, 2].min() < G - 0.3
    t = cu.fly("737", "turn", duration=8.0)
    assert np.degrees(t.attitude[-1, 0]) > 15.0  # banked right (phi > 0)
    assert t.angular_velocity[:, 0].max() > 0.05  # rolled right: p about the pilot's +x
    assert t.specific_force[-1, 2] > G  # pulled into the seat in the turn


def test_fly_refuses_unknown_names():
    with pytest.raises(ValueError, match=r"unknown aircraft 'b52'.*f16"):
        cu.fly("b52")
    with pytest.raises(ValueError, match=r"unknown manoeuvre 'loop'.*doublet"):
        cu.fly("f16", "loop")


def test_recorded_motion_round_trips_through_csv(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    m = cu.fly("f16", "doublet", duration=1.0)
    m2 = cu.AircraftMotion.from_csv(m.to_csv(tmp_path / "f16.csv"))
    np.testing.assert_allclose(m2.specific_force, m.specific_force, rtol=1e-8)
    np.testing.assert_allclose(m2.attitude, m.attitude, rtol=1e-8, atol=1e-12)


def test_end_to_end_jsbsim_run_stays_in_the_workspace(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    m = cu.fly("f16", "doublet", duration=5.0)
    r = cu.cue(m)
    assert r.status == "ok"
    assert r.t.size == 5001
    assert np.all(r.metrics.workspace_used < 0.9)
    # The platform moved and gave the doublet's onset cue with the aircraft's sign: lighter in
    # the seat while the nose goes down.
    assert np.ptp(r.u[:, 2]) > 1e-3
    k = (r.t > 1.0) & (r.t < 1.3)
    assert np.mean(r.aircraft_force[k, 2] - r.aircraft_force[0, 2]) < -0.1
    assert np.mean(r.platform_force[k, 2] - r.platform_force[0, 2]) < -0.05
    # Both perceived series start in steady state: K g on z.
    assert r.perceived_aircraft_force[0, 2] == pytest.approx(0.4 * r.aircraft_force[0, 2], rel=1e-9)


def test_bench_cueing_smoke(capsys, tmp_path, monkeypatch):
    """bench/bench_cueing.py runs (briefly) and prints its table: it cannot rot."""
    import importlib.util
    from pathlib import Path

    monkeypatch.chdir(tmp_path)
    path = Path(__file__).resolve().parents[2] / "bench" / "bench_cueing.py"
    spec = importlib.util.spec_from_file_location("bench_cueing", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--quick"]) == 0
    out = capsys.readouterr().out
    assert "| cue() |" in out and "runs/s" in out and "target at most x1.2" in out


def test_takeoff_push_is_cued_by_a_rate_limited_nose_up_tilt(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = cu.cue(cu.fly("f16", "takeoff", duration=4.0))
    assert r.status == "ok"
    w = cu.ClassicalWashout()
    assert r.aircraft_force[-1, 0] > 5.0  # the afterburner's sustained push
    assert np.max(np.abs(r.tilt_rate[:, 0])) <= w.tilt_rate_limit * (1 + 1e-12)
    assert r.tilt[-1, 0] < -0.1  # nose up (theta < 0), still rising at the rate limit
    assert r.u[-1, 3] < -0.1
    # the platform's sustained forward cue is g sin(tilt), seen at the head
    assert r.platform_force[-1, 0] == pytest.approx(9.81 * np.sin(-r.u[-1, 3]), abs=0.1)


@pytest.fixture(scope="module")
def preset_ranges():
    import hexapilot as hp

    return {n: cu.workspace_ranges(hp.Platform.preset(n)) for n in hp.Platform.preset_names}


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """Every shipped manoeuvre, flown once for the module."""
    import contextlib

    with contextlib.chdir(tmp_path_factory.mktemp("jsbsim")):
        return {(a, m): cu.fly(a, m) for a in cu.AIRCRAFT for m in cu.MANOEUVRES}


@pytest.mark.parametrize("preset", ["prototype", "full_scale"])
@pytest.mark.parametrize("aircraft", sorted(cu.AIRCRAFT))
@pytest.mark.parametrize("manoeuvre", list(cu.MANOEUVRES))
def test_default_washout_keeps_every_shipped_manoeuvre_in_the_workspace(
    preset, aircraft, manoeuvre, preset_ranges, shipped
):
    """On both presets, with each preset's default washout (cue picks it by the platform)."""
    import hexapilot as hp

    platform = hp.Platform.preset(preset)
    r = cu.cue(shipped[(aircraft, manoeuvre)], platform=platform, ranges=preset_ranges[preset])
    assert r.status == "ok", r.message
    assert np.all(r.metrics.workspace_used < 0.8), r.metrics.workspace_used
    assert r.settings["washout"] == dict(
        zip(cu.ClassicalWashout.parameter_names, map(float, cu.default_washout(preset).to_vector()))
    )
    # ... and inside the preset's limits (docs/mechanism.md, "Limits"), every 10th sample.
    rows = zip(r.u[::10], r.tau[::10], r.u_dot[::10])
    worst = max(platform.leg_margins(u, tau, v).worst.max() for u, tau, v in rows)
    assert 0.1 < worst < 1.0
