"""The shipped JSBSim manoeuvres are the manoeuvres they claim, checked against flight mechanics.

Every manoeuvre is flown once (a module fixture) and its record is checked by routes that do
not use the pilot's laws: the recorded specific force integrated along the recorded attitude
gives the velocity JSBSim reports; the recorded body rates integrated give the recorded
attitude; a level coordinated turn has the load factor 1 / cos(bank) and the turn rate
g tan(bank) / V; the sink rate at touchdown comes from the altitude's slope. The targets are
the ones flight.py states (docs/cueing.md, "The manoeuvres and their targets")."""

import contextlib

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid
from scipy.spatial.transform import Rotation

from hexapilot.cueing import flight as fl
from hexapilot.cueing.frames import body_to_pilot

pytest.importorskip("jsbsim")

FLIGHTS = [(ac, man) for ac in fl.AIRCRAFT for man in fl.MANOEUVRES]
OMEGA_EARTH = 7.292115e-5  # the Earth's rotation [rad/s] (WGS84)
R_EQUATOR = 6378137.0  # [m] (WGS84)
FT, KT, DEG = 0.3048, 1852.0 / 3600.0, np.pi / 180.0


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    with contextlib.chdir(tmp_path_factory.mktemp("jsbsim")):
        return {key: fl.fly_logged(*key) for key in FLIGHTS}


def body_to_ned(attitude):
    """Rotations from body axes to north-east-down, from Euler angles (roll, pitch, yaw)."""
    return Rotation.from_euler("ZYX", np.asarray(attitude)[:, ::-1])


def earth_terms(log):
    """Gravitation, centrifugal and Coriolis accelerations in NED [m/s^2], (N, 3): what the
    specific force is missing from the acceleration relative to the rotating Earth."""
    lat = log.latitude
    r = R_EQUATOR + log.altitude
    a = np.zeros((lat.size, 3))
    a[:, 2] = log.gravity
    # centrifugal, away from the axis: -cos(lat) sin(lat) north, -cos(lat)^2 down
    a[:, 0] -= OMEGA_EARTH**2 * r * np.cos(lat) * np.sin(lat)
    a[:, 2] -= OMEGA_EARTH**2 * r * np.cos(lat) ** 2
    omega = OMEGA_EARTH * np.column_stack([np.cos(lat), np.zeros_like(lat), -np.sin(lat)])
    return a - 2.0 * np.cross(omega, log.velocity_ned)


def effective_gravity(log):
    """What a level unaccelerated aircraft's specific force measures [m/s^2] (N,)."""
    lat = log.latitude
    return log.gravity - OMEGA_EARTH**2 * (R_EQUATOR + log.altitude) * np.cos(lat) ** 2


def cg_specific_force(motion, log):
    """The specific force at the CG in body axes: the eye's, less the lever arm's
    alpha x r + omega x (omega x r)."""
    w = body_to_pilot(motion.angular_velocity)
    wdot = np.gradient(w, motion.t, axis=0)
    lever = np.cross(wdot, log.eye) + np.cross(w, np.cross(w, log.eye))
    return body_to_pilot(motion.specific_force) - lever


# --- every manoeuvre: the record is a consistent trajectory ------------------------------


@pytest.mark.parametrize("key", FLIGHTS, ids=[f"{a}-{m}" for a, m in FLIGHTS])
def test_recorded_specific_force_integrates_to_the_reported_velocity(flights, key):
    """a = R f + g - centrifugal - 2 Omega x v, integrated, is the change of JSBSim's velocity
    (the specific force recorded at the eye, less the lever arm, turned by the recorded
    attitude)."""
    m, log = flights[key]
    f_ned = body_to_ned(m.attitude).apply(cg_specific_force(m, log))
    dv = cumulative_trapezoid(f_ned + earth_terms(log), m.t, axis=0, initial=0.0)
    err = dv - (log.velocity_ned - log.velocity_ned[0])
    assert np.abs(err).max() < 0.25, np.abs(err).max(axis=0)  # of up to 200 m/s gained
    assert np.ptp(log.velocity_ned, axis=0).max() > 1.0  # the manoeuvre changed the velocity


@pytest.mark.parametrize("key", FLIGHTS, ids=[f"{a}-{m}" for a, m in FLIGHTS])
def test_recorded_body_rates_integrate_to_the_recorded_attitude(flights, key):
    """The Euler kinematics of the body rates, phi' = p + (q sin(phi) + r cos(phi)) tan(theta),
    theta' = q cos(phi) - r sin(phi), psi' = (q sin(phi) + r cos(phi)) / cos(theta),
    integrated from the first sample, give the recorded angles within 0.15 deg (JSBSim's
    rates are relative to the Earth; the local frame turns with the transport rate)."""
    m, _ = flights[key]
    p, q, r = body_to_pilot(m.angular_velocity).T
    phi, theta, _ = m.attitude.T
    rates = np.column_stack(
        [
            p + (q * np.sin(phi) + r * np.cos(phi)) * np.tan(theta),
            q * np.cos(phi) - r * np.sin(phi),
            (q * np.sin(phi) + r * np.cos(phi)) / np.cos(theta),
        ]
    )
    angles = m.attitude[0] + cumulative_trapezoid(rates, m.t, axis=0, initial=0.0)
    err = np.abs(angles - m.attitude).max(axis=0)
    assert err.max() < 0.15 * DEG, np.degrees(err)
    assert np.ptp(m.attitude, axis=0).max() > 0.5 * DEG  # the manoeuvre turned the aircraft


@pytest.mark.parametrize("key", FLIGHTS, ids=[f"{a}-{m}" for a, m in FLIGHTS])
def test_vertical_speed_is_the_altitudes_slope(flights, key):
    """The logged vertical speed integrates to the logged altitude (the sink rates below use
    both)."""
    m, log = flights[key]
    h = log.altitude[0] + cumulative_trapezoid(log.vertical_speed, m.t, initial=0.0)
    assert np.abs(h - log.altitude).max() < 0.05
    np.testing.assert_allclose(log.vertical_speed, -log.velocity_ned[:, 2], atol=1e-9)


def test_angle_profile_is_smooth_and_reaches_its_angle():
    """Rate and acceleration are the derivatives of the angle; the acceleration has no step."""
    angle, rate, ramp, start, back = 30 * DEG, 15 * DEG, 1.5, 2.0, 15.0
    t = np.arange(0.0, 20.0, 1e-3)
    a, w, wdot = np.array([fl.angle_profile(x, angle, rate, ramp, start, back) for x in t]).T
    np.testing.assert_allclose(np.gradient(a, t), w, atol=1e-6)
    np.testing.assert_allclose(np.gradient(w, t), wdot, atol=1e-3)
    assert np.abs(np.diff(wdot)).max() < 1e-3  # continuous
    assert wdot.max() == pytest.approx(np.pi / 2 * rate / ramp, rel=1e-5)
    assert w.max() == pytest.approx(rate) and w.min() == pytest.approx(-rate)
    hold = (t > start + angle / rate + ramp) & (t < back)
    np.testing.assert_allclose(a[hold], angle)
    assert a[0] == 0.0 and a[-1] == pytest.approx(0.0, abs=1e-12)


# --- the turn ----------------------------------------------------------------------------


def turn_phases(aircraft, t):
    """Masks of the held bank (roll-in done to roll-out), its steady part (from 2 s after the
    roll-in), and the steady roll rate of the roll-in and of the roll-out."""
    bank, rate = fl.TURN["bank_deg"], fl.AIRCRAFT[aircraft]["roll_rate_deg_s"]
    ramp, t_in, t_out = fl.TURN["ramp_s"], fl.TURN["start_s"], fl.TURN["roll_out_s"]
    banked = t_in + bank / rate + ramp
    return {
        "held": (t >= banked) & (t <= t_out),
        "steady": (t >= banked + 2.0) & (t <= t_out),
        "roll_in": (t >= t_in + ramp + 0.5) & (t <= t_in + bank / rate),
        "roll_out": (t >= t_out + ramp + 0.5) & (t <= t_out + bank / rate),
        "after": t >= t_out + bank / rate + ramp + 1.0,
    }


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_turn_is_level_while_the_bank_is_held(flights, aircraft):
    m, log = flights[(aircraft, "turn")]
    held = turn_phases(aircraft, m.t)["held"]
    entry = log.altitude[np.searchsorted(m.t, fl.TURN["start_s"])]
    assert np.abs(log.altitude[held] - entry).max() < 50 * FT
    assert np.abs(log.altitude - log.altitude[0]).max() < 50 * FT  # and before and after


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_turn_is_coordinated(flights, aircraft):
    """Lateral specific force at the eye below 0.05 g throughout (the roll accelerations
    included), sideslip below half a degree."""
    m, log = flights[(aircraft, "turn")]
    g = effective_gravity(log)
    assert np.abs(m.specific_force[:, 1] / g).max() < 0.05
    assert np.abs(log.sideslip).max() < 0.5 * DEG


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_turn_holds_the_stated_bank(flights, aircraft):
    m, _ = flights[(aircraft, "turn")]
    p = turn_phases(aircraft, m.t)
    phi = np.degrees(m.attitude[:, 0])
    assert np.abs(phi[p["held"]] - fl.TURN["bank_deg"]).max() < 1.0
    assert phi[p["steady"]].mean() == pytest.approx(fl.TURN["bank_deg"], abs=0.3)
    assert np.abs(phi[p["after"]]).max() < 1.0  # wings level again
    assert np.abs(phi[m.t < fl.TURN["start_s"]]).max() < 0.01


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_turn_load_factor_is_one_over_cos_bank(flights, aircraft):
    """In a level coordinated turn the specific force holds the weight and turns the path:
    |f| = g / cos(bank), g the gravitation less the Earth's centrifugal part."""
    m, log = flights[(aircraft, "turn")]
    steady = turn_phases(aircraft, m.t)["steady"]
    n = np.linalg.norm(m.specific_force, axis=1) / effective_gravity(log)
    level_turn = 1.0 / np.cos(m.attitude[:, 0])
    ratio = n[steady] / level_turn[steady]
    assert abs(ratio.mean() - 1.0) < 0.01 and np.abs(ratio - 1.0).max() < 0.025
    assert level_turn[steady].mean() > 1.15  # the 30 deg turn's 1.155, not 1


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_turn_rate_is_g_tan_bank_over_v(flights, aircraft):
    """The heading turns at g tan(bank) / V (V the ground speed; no wind), over the steady
    bank."""
    m, log = flights[(aircraft, "turn")]
    steady = turn_phases(aircraft, m.t)["steady"]
    t, psi = m.t[steady], m.attitude[steady, 2]
    v = np.hypot(log.velocity_ned[:, 0], log.velocity_ned[:, 1])
    expected = (effective_gravity(log) * np.tan(m.attitude[:, 0]) / v)[steady]
    measured = (psi[-1] - psi[0]) / (t[-1] - t[0])
    assert measured == pytest.approx(expected.mean(), rel=0.02)
    assert measured > 0.02  # rad/s: turning right


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_turn_rolls_in_and_out_at_the_stated_rate(flights, aircraft):
    """The body roll rate, and the bank's slope, at the stated rate on the steady part of the
    roll-in and of the roll-out."""
    m, _ = flights[(aircraft, "turn")]
    p = turn_phases(aircraft, m.t)
    rate = fl.AIRCRAFT[aircraft]["roll_rate_deg_s"]
    roll = np.degrees(m.angular_velocity[:, 0])  # body p, about the pilot's +x too
    slope = np.degrees(np.gradient(m.attitude[:, 0], m.t))
    for phase, sign in (("roll_in", 1.0), ("roll_out", -1.0)):
        assert np.abs(roll[p[phase]] - sign * rate).max() < 0.1 * rate, phase
        assert np.abs(slope[p[phase]] - sign * rate).max() < 0.1 * rate, phase
    assert np.abs(roll).max() < 1.1 * rate


# --- the doublet -------------------------------------------------------------------------


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_doublet_moves_the_elevator_as_stated_and_nothing_else(flights, aircraft):
    m, log = flights[(aircraft, "doublet")]
    t0, w, d = fl.DOUBLET["start_s"], fl.DOUBLET["pulse_s"], fl.AIRCRAFT[aircraft]["doublet"]
    trim = log.elevator[0]
    up, down = (m.t >= t0) & (m.t < t0 + w), (m.t >= t0 + w) & (m.t < t0 + 2 * w)
    np.testing.assert_allclose(log.elevator[up], trim + d, atol=1e-12)
    np.testing.assert_allclose(log.elevator[down], trim - d, atol=1e-12)
    np.testing.assert_allclose(log.elevator[~(up | down)], trim, atol=1e-12)
    for control in (log.aileron, log.rudder, log.throttle):
        assert np.ptp(control) == 0.0


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_doublet_pitches_nose_down_then_up_and_stays_wings_level(flights, aircraft):
    """Elevator down first: the nose goes down (body q < 0) in the first pulse and up in the
    second; the lateral axes do not move."""
    m, _ = flights[(aircraft, "doublet")]
    t0, w = fl.DOUBLET["start_s"], fl.DOUBLET["pulse_s"]
    q = -np.degrees(m.angular_velocity[:, 1])  # body q (nose up > 0)
    assert np.abs(q[m.t < t0]).max() < 0.01  # trimmed
    assert q[(m.t > t0) & (m.t <= t0 + w)].min() < -0.5
    assert q[(m.t > t0 + w) & (m.t <= t0 + 2 * w)].max() > 0.5
    assert np.abs(np.degrees(m.attitude[:, 0])).max() < 0.01
    assert np.abs(np.degrees(m.angular_velocity[:, [0, 2]])).max() < 0.01


# --- the take-off ------------------------------------------------------------------------


def takeoff_events(aircraft, m, log):
    rate = fl.TAKEOFF["rotation_rate_deg_s"]
    q = -np.degrees(m.angular_velocity[:, 1])
    k_vr = np.argmax(log.calibrated_airspeed >= fl.AIRCRAFT[aircraft]["rotate_kts"] * KT)
    k_rise = np.argmax(q > 0.5)  # the nose starts to rise
    return rate, q, k_vr, k_rise


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_takeoff_rotates_at_vr(flights, aircraft):
    m, log = flights[(aircraft, "takeoff")]
    _, q, k_vr, k_rise = takeoff_events(aircraft, m, log)
    assert 0 < k_vr <= k_rise and m.t[k_rise] - m.t[k_vr] < 1.5
    before = m.t < m.t[k_vr]
    assert log.on_ground[before].all()
    assert np.abs(q[before & (m.t > 1.0)]).max() < 0.1  # after the struts settle under thrust
    assert np.all(log.throttle == 1.0)
    off = np.argmax(~log.on_ground.any(axis=1))  # lift-off: no wheel on the runway
    assert k_rise < off and ~log.on_ground[off:].any()


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_takeoff_rotation_rate_and_climb_attitude(flights, aircraft):
    """The pitch rises at the stated rate (its mean from 1 deg above the runway attitude to
    1 deg short of the climb attitude), without a peak above 1.3 times it, and the climb
    attitude is then held."""
    m, log = flights[(aircraft, "takeoff")]
    rate, q, _, k_rise = takeoff_events(aircraft, m, log)
    theta = np.degrees(m.attitude[:, 1])
    top = fl.AIRCRAFT[aircraft]["rotate_pitch_deg"]
    k1 = np.argmax(theta > theta[k_rise] + 1.0)
    k2 = np.argmax(theta > top - 1.0)
    assert (theta[k2] - theta[k1]) / (m.t[k2] - m.t[k1]) == pytest.approx(rate, rel=0.1)
    assert q.max() < 1.3 * rate
    assert np.abs(theta[m.t > m.t[k2] + 3.0] - top).max() < 0.5
    assert log.vertical_speed[-1] > 5.0 and log.height[-1] > 50.0  # climbing
    assert np.abs(np.degrees(m.attitude[:, 0])).max() < 0.1
    assert np.ptp(np.degrees(m.attitude[:, 2])) < 0.1  # on the runway's heading


# --- the touchdown -----------------------------------------------------------------------


def contact_index(log):
    return int(np.argmax(log.on_ground[:, 1:].any(axis=1)))  # the main wheels' first contact


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_touchdown_glides_at_the_stated_angle_until_the_flare(flights, aircraft):
    _, log = flights[(aircraft, "touchdown")]
    gamma = np.degrees(np.arcsin(log.vertical_speed / log.true_airspeed))
    glide = log.wheels > (fl.TOUCHDOWN["flare_ft"] + 15.0) * FT  # before the flare
    assert glide[:60].all()
    np.testing.assert_allclose(gamma[glide], -fl.TOUCHDOWN["glide_deg"], atol=0.3)
    assert log.height[0] == pytest.approx(fl.TOUCHDOWN["start_ft"] * FT, abs=0.01)
    assert np.all(log.throttle[contact_index(log) :] == 0.0)  # idle from the flare


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_touchdown_sink_rate_at_contact(flights, aircraft):
    """The sink rate at the main wheels' contact, from the altitude's slope over the last
    0.25 s before it, is the stated one within 1 ft/s (from about 13 ft/s on the glide)."""
    m, log = flights[(aircraft, "touchdown")]
    k = contact_index(log)
    last = (m.t > m.t[k] - 0.25) & (m.t < m.t[k])
    slope = np.polyfit(m.t[last], log.altitude[last], 1)[0]
    target = fl.TOUCHDOWN["sink_ft_s"]
    assert -slope / FT == pytest.approx(target, abs=1.0)
    assert -log.vertical_speed[0] / FT > 10.0


@pytest.mark.parametrize("aircraft", fl.AIRCRAFT)
def test_touchdown_flare_lowers_the_sink_and_the_wheels_stay_down(flights, aircraft):
    """Through the flare the sink rate only falls (never back up by 0.3 ft/s), the
    specific force holds more than the weight, the main wheels do not leave the runway again
    and the nose wheel is down before the end; no lateral motion."""
    m, log = flights[(aircraft, "touchdown")]
    k = contact_index(log)
    sink = -log.vertical_speed / FT
    i = np.arange(sink.size)
    flare = (i >= np.argmax(sink < 0.9 * sink[0])) & (i < k)
    s = sink[flare]
    assert (s - np.minimum.accumulate(s)).max() < 0.3  # never back up by more than 0.3 ft/s
    n = np.linalg.norm(cg_specific_force(m, log), axis=1) / effective_gravity(log)
    assert n[flare].mean() > 1.02
    assert log.on_ground[k:, 1:].all() and log.on_ground[-1].all()
    assert np.abs(np.degrees(m.attitude[:, 0])).max() < 0.1
    assert np.abs(m.specific_force[:, 1]).max() < 0.1
