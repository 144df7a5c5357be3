"""The objective motion cueing test and the transport delay, against independent
computations: the sinusoid fit against scipy.signal, the washout's command against its own
transfer functions (scipy.signal.freqresp), the loop against the command, statuses of points
the platform cannot follow, Part 60's verdicts from the numbers, and the command line."""

import math

import numpy as np
import pytest
from scipy import signal

import hexapilot as hp
from hexapilot import cueing as cu
from hexapilot.cli import main
from hexapilot.cueing import delay as dl
from hexapilot.cueing import omct as om


def test_the_test_list_and_frequencies():
    assert om.TEST_NAMES == (
        "roll",
        "pitch",
        "yaw",
        "surge",
        "sway",
        "heave",
        "pitch->surge",
        "roll->sway",
        "surge->pitch",
        "sway->roll",
    )
    w = np.array(om.FREQUENCIES)
    assert w.size == 12 and w[0] == pytest.approx(0.1) and w[-1] == pytest.approx(15.849, abs=1e-3)
    np.testing.assert_allclose(np.diff(np.log10(w)), 0.2)


def test_fit_sinusoid_recovers_a_filters_response_from_lsim():
    """Steady state of a known filter (lsim) fitted at omega equals its freqresp."""
    H = signal.TransferFunction([2.0, 0.0], [1.0, 1.4, 1.0])  # a band-pass
    for omega in (0.3, 1.0, 4.0):
        period = 2 * np.pi / omega
        t = np.linspace(0, 30 / omega + 3 * period, 20001)
        _, y, _ = signal.lsim(H, np.sin(omega * t), t)
        win = t >= t[-1] - 3 * period
        x_hat, _ = om.fit_sinusoid(t[win], np.sin(omega * t[win]), omega)
        y_hat, res = om.fit_sinusoid(t[win], y[win], omega)
        _, want = signal.freqresp(H, [omega])
        assert y_hat / x_hat == pytest.approx(want[0], rel=2e-3)
        assert res < 1e-2
    # Offset and drift are absorbed; the phasor of a sin(w t) + b cos(w t) is b - j a.
    t = np.linspace(0, 2 * np.pi, 801)
    y_hat, res = om.fit_sinusoid(t, 3 * np.sin(t) - 2 * np.cos(t) + 5 + 0.1 * t, 1.0)
    assert y_hat == pytest.approx(-2 - 3j, abs=1e-10) and res < 1e-10


def _hp2(w, z):
    return signal.TransferFunction([1.0, 0.0, 0.0], [1.0, 2 * z * w, w * w])


@pytest.mark.parametrize("omega", [2.512, 6.31, 15.849])
def test_heave_command_is_the_third_order_high_pass_and_the_loop_follows(omega):
    """Heave alone: the head's specific force is the washout's a_p = s_f HP2(s) HP1(s) f_z
    (no tilt, no rotation), so the command's gain and phase are scipy's; the loop (CTC with the
    plant as its model) adds at most a few tenths of a degree."""
    w = cu.ClassicalWashout()
    wn, z, wb, sf = w.hp_frequency[2], w.hp_damping[2], w.hp_break[2], w.force_scale[2]
    num = np.polymul(sf * np.array([1.0, 0.0, 0.0]), [1.0, 0.0])
    den = np.polymul([1.0, 2 * z * wn, wn * wn], [1.0, wb])
    _, want = signal.freqresp(signal.TransferFunction(num, den), [omega])
    p = om.omct_point("heave", omega, settle_time=6.0, fit_periods=2)
    assert p.status == "ok"
    assert p.command_gain == pytest.approx(abs(want[0]), rel=5e-3)
    assert math.degrees(abs(np.angle(np.exp(1j * (p.command_phase - np.angle(want[0])))))) < 0.5
    assert p.gain == pytest.approx(p.command_gain, rel=5e-3)
    assert abs(math.degrees(p.phase - p.command_phase)) < 0.5


@pytest.mark.parametrize("preset", ["prototype", "full_scale"])
def test_yaw_is_the_rotational_high_pass_on_both_presets(preset):
    """Yaw alone: the platform's yaw rate is s_w s^2 / (s^2 + 2 zeta_r w_r s + w_r^2) of the
    aircraft's (no tilt coordination about z)."""
    platform = hp.Platform.preset(preset)
    w = cu.default_washout(platform)
    H = _hp2(w.rot_frequency[2], w.rot_damping[2])
    r = om.run_omct(platform, tests=["yaw"], frequencies=[0.5, 3.0], settle_time=8.0)
    for p in r.points:
        _, want = signal.freqresp(H, [p.omega])
        want = w.rate_scale[2] * want[0]
        assert p.status == "ok"
        assert p.gain == pytest.approx(abs(want), rel=5e-3)
        assert abs(math.degrees(np.angle(np.exp(1j * (p.phase - np.angle(want)))))) < 0.5


def test_tilt_coordination_shows_in_surge_to_pitch_at_low_frequency():
    """A slow surge force is cued by a tilt: theta = -asin(s_f f_x / g), i.e. a gain of s_f in
    angle per (f_x / g) with the sign in the phase (180 deg), less the low-pass's lag."""
    p = om.omct_point("surge->pitch", 0.1)
    w = cu.ClassicalWashout()
    assert p.status == "ok"
    assert p.gain == pytest.approx(w.force_scale[0], rel=0.02)
    assert abs(math.degrees(p.phase)) > 170


def test_points_the_platform_cannot_follow_are_statuses_not_crashes():
    wide = cu.ClassicalWashout(force_scale=[1.0] * 3, force_limit=[50.0] * 3)
    p = om.omct_point("heave", 1.0, amplitude=20.0, washout=wide, settle_time=2.0, fit_periods=1)
    assert p.status == "workspace" and math.isnan(p.gain) and "heave" in p.message
    p = om.omct_point("heave", 6.31, amplitude=10.0, settle_time=2.0, fit_periods=1)
    assert p.status == "input_limited" and np.isfinite(p.gain)
    p = om.omct_point("surge", 1.585, amplitude=3.0, settle_time=4.0, fit_periods=1)
    assert p.status == "tilt_rate_limited" and np.isfinite(p.gain)
    p = om.omct_point("heave", 6.31, settle_time=2.0, fit_periods=1, torque_limit=0.5)
    assert p.status in ("saturated", "workspace", "error_bound")
    with pytest.raises(ValueError, match="unknown OMCT test 'spin'"):
        om.omct_point("spin", 1.0)
    with pytest.raises(ValueError, match="omega"):
        om.omct_point("heave", -1.0)
    with pytest.raises(ValueError, match="amplitude"):
        om.omct_point("heave", 1.0, amplitude=0.0)
    with pytest.raises(ValueError, match="amplitudes: unknown"):
        om.run_omct(tests=["heave"], frequencies=[1.0], amplitudes={"hover": 1.0})


def test_the_delay_finds_a_known_delay_and_verdicts_follow_the_numbers():
    t = np.arange(0, 1, 1e-3)
    y = np.where(t >= 0.5 + 0.037, 1.0, 0.0)
    assert dl._first_crossing(t, y, 0.1, 0.5) == pytest.approx(0.037, abs=1e-9)
    axes = [dl.DelayAxis("surge", 1.0, 0.2, 0.0, 0.1, "ok")]
    v = dl.DelayResult(axes, 1e-3, 0.1).verdicts()
    assert v == {
        "aeroplane, Levels A and B": True,
        "aeroplane, Levels C and D": False,
        "helicopter, Level B": False,
        "helicopter, Levels C and D": False,
    }
    failed = dl.DelayResult(
        [dl.DelayAxis("surge", 1.0, float("nan"), 0, 0, "workspace")], 1e-3, 0.1
    )
    assert failed.worst == math.inf and not any(failed.verdicts().values())


def test_the_chains_delay_is_within_a_step_on_both_presets():
    """CTC feeds the commanded acceleration forward through the exact model: the platform's
    acceleration at the head answers the step at the step's own sample."""
    for preset in ("prototype", "full_scale"):
        d = cu.transport_delay(hp.Platform.preset(preset), duration=1.0)
        assert [a.test for a in d.axes] == ["roll", "pitch", "yaw", "surge", "sway", "heave"]
        assert all(a.status == "ok" for a in d.axes)
        assert 0.0 <= d.worst <= d.dt
        assert all(d.verdicts().values())


def test_omct_command_writes_table_figure_and_report(tmp_path, capsys):
    out = tmp_path / "omct"
    code = main(
        [
            "omct",
            "--out",
            str(out),
            "--platform",
            "full_scale",
            "--tests",
            "heave,pitch->surge",
            "--frequencies",
            "1,10",
        ]
    )
    assert code == 0, capsys.readouterr()
    for name in ("REPORT.md", "omct.csv", "omct.md", "omct.png", "delay.csv"):
        assert (out / name).is_file(), name
    rows = [ln for ln in (out / "omct.csv").read_text().splitlines() if not ln.startswith("#")]
    assert len(rows) == 1 + 4 and rows[0].startswith("test,omega_rad_s")
    report = (out / "REPORT.md").read_text()
    assert "platform full_scale" in report
    assert "| aeroplane, Levels C and D | 150 |" in report and "pass" in report


def test_omct_and_cue_refuse_an_unknown_platform_naming_it(tmp_path, capsys):
    for cmd in (["omct", "--quick"], ["cue", "--aircraft", "f16"]):
        code = main(cmd + ["--out", str(tmp_path / "x"), "--platform", "huge"])
        err = capsys.readouterr().err
        assert code == 2 and "--platform 'huge'" in err and "full_scale" in err, err
    code = main(["omct", "--out", str(tmp_path / "y"), "--tests", "spin"])
    assert code == 2 and "spin" in capsys.readouterr().err


def test_platform_files_and_presets_reach_simulate(tmp_path, capsys):
    f = hp.Platform.preset("full_scale").to_toml(tmp_path / "big.toml")
    for value in (str(f), "full_scale"):
        out = tmp_path / ("sim_" + value.replace("/", "_"))
        code = main(
            [
                "simulate",
                "--scenario",
                "path1",
                "--genes",
                "paper",
                "--platform",
                value,
                "--out",
                str(out),
            ]
            + ["--no-plots", "--t-span", "0.5"]
        )
        assert code == 0, capsys.readouterr()
        text = (out / "config.toml").read_text()
        assert "platform_mass = 750.0" in text
    bad = tmp_path / "bad.toml"
    bad.write_text("[platform]\ncrank_length = -1.0\n")
    code = main(
        ["simulate", "--scenario", "path1", "--genes", "paper", "--platform", str(bad)]
        + ["--out", str(tmp_path / "z")]
    )
    err = capsys.readouterr().err
    assert code == 2 and "--platform" in err and "crank_length" in err, err


def test_quick_omct_on_the_full_scale_preset_follows_every_point(tmp_path, capsys):
    """The reduced OMCT (--quick: 10 tests x 6 frequencies): every point followed, each with a
    status of the documented set; the slow tilt-coordinated surge at 1.6 rad/s hits the tilt
    rate limit (1 m/s^2 x 0.7 through the tilt low-pass asks for 2.5 deg of tilt at 1.6 rad/s,
    i.e. 4 deg/s, above the 3 deg/s limit)."""
    out = tmp_path / "q"
    code = main(["omct", "--quick", "--platform", "full_scale", "--no-plots", "--out", str(out)])
    assert code == 0, capsys.readouterr()
    rows = [
        ln.split(",")
        for ln in (out / "omct.csv").read_text().splitlines()
        if not ln.startswith("#")
    ]
    assert len(rows) == 1 + 60
    status = {(r[0], round(float(r[1]), 3)): r[3] for r in rows[1:]}
    assert set(status.values()) <= {"ok", "tilt_rate_limited"}
    assert status[("surge", 1.585)] == "tilt_rate_limited"
    assert status[("yaw", 1.585)] == "ok"
