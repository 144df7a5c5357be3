"""Aircraft manoeuvres from JSBSim, recorded at the pilot's head (needs ``hexapilot[aircraft]``).

Each manoeuvre starts from a trim (``FGFDMExec.do_trim``: 1 = full trim in flight, 2 = on the
ground) and is then flown by a pilot written here (:class:`_Pilot`): feedback laws on what a
pilot or an autopilot reads (bank, rates, altitude, vertical speed, load factor, sideslip),
towards the targets stated in :data:`DOUBLET`, :data:`TURN`, :data:`TAKEOFF`,
:data:`TOUCHDOWN` and per aircraft in :data:`AIRCRAFT` (docs/cueing.md, "The manoeuvres and
their targets", and "The pilot's laws" for the laws and gains).
Neither aircraft file ships an autopilot: the f16 folder holds the fly-by-wire flight
controls (stick commands roll rate and pitch rate or g, the rudder loop damps yaw rate and
lateral load) and the pushback and hook systems; the 737 holds direct surfaces and a yaw
damper. The laws act on the stick (f16) or the surfaces (737) through those controls.

The aircraft models are loaded from the installed ``jsbsim`` package (never copied). Recorded
every JSBSim step at ``rate`` Hz, in the pilot's frame (:mod:`hexapilot.cueing.frames`):

=========================================  ==========  ==================================
JSBSim property                            unit        becomes
=========================================  ==========  ==================================
accelerations/a-pilot-{x,y,z}-ft_sec2      ft/s^2      specific_force (x 0.3048, body to pilot)
velocities/{p,q,r}-rad_sec                 rad/s       angular_velocity (body to pilot)
attitude/{phi,theta,psi}-rad               rad         attitude (psi unwrapped)
=========================================  ==========  ==================================

``a-pilot-*`` is the acceleration at the pilot's eye point (``<location name="EYEPOINT">`` of
the aircraft file) with gravity excluded, i.e. the specific force, in body axes.
:func:`fly_logged` also returns a :class:`FlightLog` of the flight's other quantities (altitude,
speeds, sideslip, controls, weight on wheels) for checks against flight mechanics.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass

import numpy as np

from hexapilot.cueing.frames import body_to_pilot
from hexapilot.cueing.motion import AircraftMotion

FT = 0.3048  # m per ft
KT = 1852.0 / 3600.0  # m/s per knot
#: Standard gravity [m/s^2]: JSBSim's unit of the load factors (accelerations/Nz, n-pilot-*).
G0 = 9.80665

#: The aircraft shipped with manoeuvres: speeds, targets, and the gains of their pilot's laws
#: (:class:`_Pilot`; docs/cueing.md, "The pilot's laws", says what each gain multiplies).
#: Gains give normalised controls (-1..1) from errors in rad, rad/s, m/s and g; they were
#: tuned by hand on these manoeuvres.
AIRCRAFT = {
    "f16": {
        "cruise_kts": 300.0,  # calibrated, at CRUISE_ALTITUDE_FT (doublet, turn)
        "approach_kts": 160.0,  # calibrated, on the glide (touchdown)
        "rotate_kts": 150.0,  # V_R, calibrated (take-off)
        "rotate_pitch_deg": 10.0,  # the attitude the rotation ends at (take-off)
        "doublet": 0.05,  # elevator (stick) amplitude, normalised
        "roll_rate_deg_s": 15.0,  # the turn's roll rate, in and out
        "takeoff_s": 20.0,
        "flaps": 0.0,
        "ground_spoilers": False,  # lift dumpers deployed at touchdown
        "ground_agl_ft": 4.0,  # the CG's height above the runway given to the ground trim
        "gains": {
            "roll": {"rate_ff": 0.39, "roll_lag_s": 0.1, "bank": 2.0, "rate": 0.3, "bank_i": 0.3},
            "yaw": {"yaw_rate_ff": -100.0, "sideslip": -50.0, "sideslip_i": -100.0, "limit": 5.0},
            "load": {"load": 1.0, "pitch_rate": 0.0},
            "altitude": {"altitude": 0.5, "climb": 1.0, "climb_i": 0.5},
            "flare": {"climb": 1.0, "climb_i": 0.5},
            "pitch": {"attitude": 2.0, "rate": 10.0, "rate_i": 20.0, "pull": 1.0},
        },
    },
    "737": {
        "cruise_kts": 250.0,
        "approach_kts": 145.0,
        "rotate_kts": 145.0,
        "rotate_pitch_deg": 8.0,
        "doublet": 0.1,  # elevator amplitude, normalised (0.1 is 1.7 deg of surface)
        "roll_rate_deg_s": 5.0,
        "takeoff_s": 45.0,
        "flaps": 1.0,
        "ground_spoilers": True,
        "ground_agl_ft": 6.0,
        "gains": {
            "roll": {"rate_ff": 1.62, "roll_lag_s": 0.55, "bank": 2.0, "rate": 3.0, "bank_i": 0.5},
            "yaw": {"yaw_rate_ff": -1.0, "sideslip": -4.0, "sideslip_i": -4.0, "limit": 1.0},
            "load": {"load": 3.0, "pitch_rate": 3.0},
            "altitude": {"altitude": 0.5, "climb": 1.0, "climb_i": 0.5},
            "flare": {"climb": 0.5, "climb_i": 0.1},
            "pitch": {"attitude": 2.0, "rate": 20.0, "rate_i": 10.0, "pull": 1.0},
        },
    },
}
#: Manoeuvres and their default durations [s] (the take-off's is per aircraft).
MANOEUVRES = {"doublet": 10.0, "turn": 25.0, "takeoff": None, "touchdown": 15.0}
#: The manoeuvre `hexapilot cue --aircraft A` flies when none is named.
DEFAULT_MANOEUVRE = "doublet"
CRUISE_ALTITUDE_FT = 10000.0

# The manoeuvres' targets (docs/cueing.md, "The manoeuvres and their targets").
#: The doublet: elevator trim + amplitude (AIRCRAFT "doublet") from start_s for pulse_s, then
#: trim - amplitude for pulse_s, then trim; no other control moves.
DOUBLET = {"start_s": 1.0, "pulse_s": 1.0}
#: The turn: from start_s, roll at the aircraft's roll_rate_deg_s to bank_deg, hold it level
#: and coordinated, and from roll_out_s roll back to wings level at the same rate. The roll
#: rate rises and falls along half cosines of ramp_s (the eye, above the roll axis, feels a
#: roll acceleration as a sideways force).
TURN = {"bank_deg": 30.0, "start_s": 2.0, "roll_out_s": 15.0, "ramp_s": 1.5}
#: The take-off: full throttle, brakes off; from V_R (AIRCRAFT "rotate_kts") the stick comes
#: back until the nose rises, which it then does at rotation_rate_deg_s to the aircraft's
#: rotate_pitch_deg (the rate falling to zero along a half cosine of ramp_s), then held.
TAKEOFF = {"rotation_rate_deg_s": 3.0, "ramp_s": 0.5}
#: The touchdown: trimmed on a glide_deg glide from start_ft (the CG's height above the
#: runway), no pilot input until the flare. The flare: idle, and the vertical speed commanded
#: to fall with the height h of the main wheels, -(h / tau + sink), from the glide's sink at
#: flare_ft to sink_ft_s at contact (an exponential flare); h is predicted lead_s ahead, to
#: make up for the lag of the path behind the elevator. On contact the nose is lowered at
#: derotation_rate_deg_s (reached along a half cosine of ramp_s) until the nose wheel is down;
#: then the stick is released. No brakes.
TOUCHDOWN = {
    "glide_deg": 3.0,
    "start_ft": 60.0,
    "flare_ft": 30.0,
    "sink_ft_s": 2.0,
    "lead_s": 1.0,
    "derotation_rate_deg_s": 2.0,
    "ramp_s": 1.0,
}

#: The properties of a FlightLog: field name, JSBSim property, factor to SI.
LOG_PROPERTIES = (
    ("altitude", "position/h-sl-ft", FT),
    ("height", "position/h-agl-ft", FT),
    ("true_airspeed", "velocities/vt-fps", FT),
    ("calibrated_airspeed", "velocities/vc-kts", KT),
    ("vertical_speed", "velocities/h-dot-fps", FT),
    ("sideslip", "aero/beta-rad", 1.0),
    ("alpha", "aero/alpha-rad", 1.0),
    ("gravity", "accelerations/gravity-ft_sec2", FT),
    ("latitude", "position/lat-geod-rad", 1.0),
    ("elevator", "fcs/elevator-cmd-norm", 1.0),
    ("aileron", "fcs/aileron-cmd-norm", 1.0),
    ("rudder", "fcs/rudder-cmd-norm", 1.0),
    ("throttle", "fcs/throttle-cmd-norm[0]", 1.0),
)
_VELOCITY = ("velocities/v-north-fps", "velocities/v-east-fps", "velocities/v-down-fps")
_EYE = ("metrics/eyepoint-x-in", "metrics/eyepoint-y-in", "metrics/eyepoint-z-in")
_CG = ("inertia/cg-x-in", "inertia/cg-y-in", "inertia/cg-z-in")
_WOW = tuple(f"gear/unit[{i}]/WOW" for i in range(3))  # nose, left main, right main
_MAIN_AGL = ("gear/unit[1]/AGL-ft", "gear/unit[2]/AGL-ft")


@dataclass(frozen=True)
class FlightLog:
    """What happened in a JSBSim flight besides the motion at the head, every recorded sample.

    SI units; ``velocity_ned`` in the local north-east-down frame, ``eye`` in aircraft body
    axes (x fwd, y right, z down). Controls are the normalised commands in effect over the
    step that starts at the sample.

    Attributes
    ----------
    t : ndarray (N,)
        Times [s], those of the motion.
    altitude, height : ndarray (N,)
        The CG's altitude above sea level and height above the ground [m].
    wheels : ndarray (N,)
        The lower main wheel's height above the ground [m].
    true_airspeed, calibrated_airspeed : ndarray (N,)
        [m/s].
    vertical_speed : ndarray (N,)
        Rate of climb [m/s], positive up.
    sideslip, alpha : ndarray (N,)
        Aerodynamic angles [rad].
    gravity : ndarray (N,)
        JSBSim's gravitation at the aircraft [m/s^2] (the Earth's rotation not included).
    latitude : ndarray (N,)
        Geodetic latitude [rad].
    elevator, aileron, rudder, throttle : ndarray (N,)
        Pilot's commands, normalised (-1..1; throttle 0..1); on the f16 the stick of its
        fly-by-wire controls.
    velocity_ned : ndarray (N, 3)
        The CG's velocity relative to the Earth [m/s], north, east, down.
    eye : ndarray (N, 3)
        The pilot's eye point relative to the CG, in body axes [m].
    on_ground : ndarray (N, 3) of bool
        Weight on the nose, left main and right main wheels.
    """

    t: np.ndarray
    altitude: np.ndarray
    height: np.ndarray
    wheels: np.ndarray
    true_airspeed: np.ndarray
    calibrated_airspeed: np.ndarray
    vertical_speed: np.ndarray
    sideslip: np.ndarray
    alpha: np.ndarray
    gravity: np.ndarray
    latitude: np.ndarray
    elevator: np.ndarray
    aileron: np.ndarray
    rudder: np.ndarray
    throttle: np.ndarray
    velocity_ned: np.ndarray
    eye: np.ndarray
    on_ground: np.ndarray


@contextlib.contextmanager
def _quiet():
    """Silence JSBSim's banner and trim report (written by C++ to file descriptor 1)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _import_jsbsim():
    try:
        import jsbsim
    except ImportError as e:  # pragma: no cover - the extra is part of [test]
        raise ImportError("fly() needs JSBSim: pip install 'hexapilot[aircraft]'") from e
    return jsbsim


def _all(fdm, name: str, value: float, engines: int = 4):
    for i in range(engines):
        fdm[f"{name}[{i}]"] = value


def _set_up(fdm, jsbsim, aircraft: str, manoeuvre: str) -> None:
    """Initial conditions and trim for the manoeuvre."""
    a = AIRCRAFT[aircraft]
    fdm["ic/psi-true-deg"] = 0.0
    if manoeuvre == "takeoff":
        fdm["ic/h-agl-ft"] = a["ground_agl_ft"]
        fdm["ic/vc-kts"] = 0.0
        mode = 2
    elif manoeuvre == "touchdown":
        fdm["ic/h-agl-ft"] = TOUCHDOWN["start_ft"]
        fdm["ic/vc-kts"] = a["approach_kts"]
        fdm["ic/gamma-deg"] = -TOUCHDOWN["glide_deg"]
        mode = 1
    else:
        fdm["ic/h-sl-ft"] = CRUISE_ALTITUDE_FT
        fdm["ic/vc-kts"] = a["cruise_kts"]
        fdm["ic/gamma-deg"] = 0.0
        mode = 1
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    gear_down = manoeuvre in ("takeoff", "touchdown")
    fdm["gear/gear-cmd-norm"] = 1.0 if gear_down else 0.0
    fdm["fcs/flap-cmd-norm"] = a["flaps"] if gear_down else 0.0
    try:
        fdm.do_trim(mode)
    except jsbsim.BaseError as e:  # TrimFailureError and JSBSim's other errors
        raise RuntimeError(f"JSBSim could not trim {aircraft} for the {manoeuvre} ({e})") from None


def angle_profile(t: float, angle: float, rate: float, ramp: float, start: float, back: float):
    """An angle commanded to change at a rate and back: the turn's bank, the rotation's pitch.

    From ``start`` the rate rises to ``rate`` in ``ramp`` along a half cosine, holds, and falls
    back to zero in ``ramp`` the same way as the angle reaches ``angle``; from ``back`` the
    same profile mirrored returns the angle to zero. The angle's acceleration is continuous (no
    step of control), at most pi / 2 * rate / ramp.

    Parameters
    ----------
    t : float
        Time [s].
    angle, rate, ramp : float
        The angle [rad], the rate [rad/s] (> 0) and the time of its rise and fall [s], with
        angle >= rate * ramp.
    start, back : float
        Times the change and the return start [s], back >= start + angle / rate + ramp
        (``inf``: no return).

    Returns
    -------
    (float, float, float)
        The angle [rad], its rate [rad/s] and acceleration [rad/s^2] commanded.
    """
    if t >= back:
        a, w, wdot = angle_profile(t - back + start, angle, rate, ramp, start, np.inf)
        return angle - a, -w, -wdot
    s = t - start
    total = angle / rate + ramp  # duration of the change
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= total:
        return angle, 0.0, 0.0
    if ramp <= s <= total - ramp:  # steady rate
        return rate * (s - 0.5 * ramp), rate, 0.0
    if s < ramp:  # rising rate
        return _half_cosine(s, rate, ramp)
    a, w, wdot = _half_cosine(total - s, rate, ramp)  # falling rate, mirrored
    return angle - a, w, -wdot


def _half_cosine(s: float, rate: float, ramp: float):
    """Angle, rate and acceleration of a rate rising from 0 to ``rate`` as (1 - cos(pi s / ramp)) / 2."""
    w = np.pi / ramp
    return (
        0.5 * rate * (s - np.sin(w * s) / w),
        0.5 * rate * (1.0 - np.cos(w * s)),
        0.5 * rate * w * np.sin(w * s),
    )


class _Pilot:
    """The pilot's laws of one flight, on what a pilot or an autopilot reads.

    - bank through aileron: roll-rate feed-forward through a first-order roll mode, bank and
      roll-rate errors, the bank error's integral;
    - coordination through rudder: feed-forward of the coordinated turn's yaw rate, sideslip
      and its integral;
    - vertical speed through elevator: the load factor 1 / cos(bank) + hddot_c / g corrected
      by the vertical-speed error and its integral, followed by the elevator (on the f16, the
      stick of its fly-by-wire controls) with pitch-rate damping; altitude hold commands a
      vertical speed proportional to the altitude error;
    - pitch attitude through elevator: a pitch rate q_c + k (theta_c - theta), followed through
      its error and the error's integral (rotation and derotation).

    Gains are :data:`AIRCRAFT`'s. Integrators run only while their law flies; commands are
    clipped to the controls' range, and start from the trim's (``do_trim``).
    """

    def __init__(self, fdm, aircraft: str, dt: float):
        self.fdm, self.dt = fdm, dt
        self.k = AIRCRAFT[aircraft]["gains"]
        self.elevator0 = fdm["fcs/elevator-cmd-norm"]
        self.aileron0 = fdm["fcs/aileron-cmd-norm"]
        self.rudder0 = fdm["fcs/rudder-cmd-norm"]
        self.h0 = fdm["position/h-sl-ft"] * FT
        self.i_bank = self.i_beta = self.i_climb = self.i_pitch = 0.0

    def bank(self, phi_c: float, p_c: float, pdot_c: float) -> None:
        """Aileron towards the bank phi_c [rad] at the roll rate p_c [rad/s] (its rate pdot_c)."""
        f, k = self.fdm, self.k["roll"]
        e = phi_c - f["attitude/phi-rad"]
        self.i_bank += e * self.dt
        cmd = self.aileron0 + k["rate_ff"] * (p_c + k["roll_lag_s"] * pdot_c) + k["bank"] * e
        cmd += k["rate"] * (p_c - f["velocities/p-rad_sec"]) + k["bank_i"] * self.i_bank
        f["fcs/aileron-cmd-norm"] = float(np.clip(cmd, -1.0, 1.0))

    def coordinate(self) -> None:
        """Rudder towards zero sideslip, with the feed-forward of the yaw rate
        g sin(bank) cos(pitch) / V of a coordinated turn."""
        f, k = self.fdm, self.k["yaw"]
        beta = f["aero/beta-rad"]
        self.i_beta += beta * self.dt
        phi, theta = f["attitude/phi-rad"], f["attitude/theta-rad"]
        r_c = G0 * np.sin(phi) * np.cos(theta) / (f["velocities/vt-fps"] * FT)
        cmd = self.rudder0 + k["yaw_rate_ff"] * r_c + k["sideslip"] * beta
        cmd += k["sideslip_i"] * self.i_beta
        f["fcs/rudder-cmd-norm"] = float(np.clip(cmd, -k["limit"], k["limit"]))

    def climb(self, k: dict, hdot_c: float, hddot_c: float = 0.0) -> None:
        """Elevator towards the vertical speed hdot_c [m/s] (its rate hddot_c [m/s^2]), with
        the gains k of the altitude hold or of the flare."""
        f, kn = self.fdm, self.k["load"]
        e = hdot_c - f["velocities/h-dot-fps"] * FT
        self.i_climb += e * self.dt
        hddot = hddot_c + k["climb"] * e + k["climb_i"] * self.i_climb
        n_c = 1.0 / np.cos(f["attitude/phi-rad"]) + hddot / G0
        cmd = self.elevator0 - kn["load"] * (n_c - f["accelerations/Nz"])
        cmd += kn["pitch_rate"] * f["velocities/q-rad_sec"]
        f["fcs/elevator-cmd-norm"] = float(np.clip(cmd, -1.0, 1.0))

    def hold_altitude(self) -> None:
        """Elevator: the climb law towards the altitude at the start."""
        h, k = self.fdm["position/h-sl-ft"] * FT, self.k["altitude"]
        self.climb(k, k["altitude"] * (self.h0 - h))

    def pitch_from(self, elevator: float, q_c: float) -> None:
        """Start the pitch law without a jump: its integral set so that it commands
        ``elevator`` with the attitude on target and the pitch rate q_c [rad/s] commanded."""
        k = self.k["pitch"]
        e = q_c - self.fdm["velocities/q-rad_sec"]
        self.i_pitch = (self.elevator0 - k["rate"] * e - elevator) / k["rate_i"]

    def pitch(self, theta_c: float, q_c: float = 0.0) -> None:
        """Elevator towards the attitude theta_c [rad] at the pitch rate q_c [rad/s] (nose up
        is elevator up, < 0)."""
        f, k = self.fdm, self.k["pitch"]
        e = q_c + k["attitude"] * (theta_c - f["attitude/theta-rad"]) - f["velocities/q-rad_sec"]
        self.i_pitch += e * self.dt
        cmd = self.elevator0 - k["rate"] * e - k["rate_i"] * self.i_pitch
        f["fcs/elevator-cmd-norm"] = float(np.clip(cmd, -1.0, 1.0))


def _law(fdm, aircraft: str, manoeuvre: str, dt: float):
    """The control law of a manoeuvre: law(t) sets the commands for the step from t."""
    a = AIRCRAFT[aircraft]
    pilot = _Pilot(fdm, aircraft, dt)

    if manoeuvre == "doublet":
        d, t0, w = a["doublet"], DOUBLET["start_s"], DOUBLET["pulse_s"]

        def law(t):
            pulse = d if t0 <= t < t0 + w else -d if t0 + w <= t < t0 + 2 * w else 0.0
            fdm["fcs/elevator-cmd-norm"] = pilot.elevator0 + pulse

    elif manoeuvre == "turn":
        bank = np.radians(TURN["bank_deg"])
        rate = np.radians(a["roll_rate_deg_s"])

        def law(t):
            pilot.bank(
                *angle_profile(t, bank, rate, TURN["ramp_s"], TURN["start_s"], TURN["roll_out_s"])
            )
            pilot.coordinate()
            pilot.hold_altitude()

    elif manoeuvre == "takeoff":
        rate = np.radians(TAKEOFF["rotation_rate_deg_s"])
        top = np.radians(a["rotate_pitch_deg"])
        pull = a["gains"]["pitch"]["pull"]
        ramp = TAKEOFF["ramp_s"]
        state = {"pull": None, "rotate": None}

        def law(t):
            _all(fdm, "fcs/throttle-cmd-norm", 1.0)
            for b in ("left", "right", "center"):
                fdm[f"fcs/{b}-brake-cmd-norm"] = 0.0
            if state["pull"] is None and fdm["velocities/vc-kts"] >= a["rotate_kts"]:
                state["pull"] = t  # V_R: the stick comes back until the nose rises
            if state["pull"] is None:
                return
            q = fdm["velocities/q-rad_sec"]
            if state["rotate"] is None and (q >= rate or not fdm[_WOW[0]]):
                state["rotate"] = (t, fdm["attitude/theta-rad"])
                pilot.pitch_from(fdm["fcs/elevator-cmd-norm"], rate)
            if state["rotate"] is None:
                cmd = pilot.elevator0 - pull * (t - state["pull"])
                fdm["fcs/elevator-cmd-norm"] = max(cmd, -1.0)
                return
            # then the attitude rises at the rotation rate to the climb attitude, the rate
            # falling to zero in a half cosine (the profile entered at its steady rate)
            t_r, theta_r = state["rotate"]
            skipped = 0.5 * rate * ramp  # the angle the profile's rise would have covered
            theta, q_c, _ = angle_profile(
                t - t_r + ramp, top - theta_r + skipped, rate, ramp, 0.0, np.inf
            )
            pilot.pitch(theta_r - skipped + theta, q_c)

    else:  # touchdown
        flare = TOUCHDOWN["flare_ft"] * FT
        sink = TOUCHDOWN["sink_ft_s"] * FT
        derotate = np.radians(TOUCHDOWN["derotation_rate_deg_s"])
        ramp = TOUCHDOWN["ramp_s"]
        lead = TOUCHDOWN["lead_s"]
        state = {"flare": False, "contact": None, "nose": False}

        def law(t):
            hdot = fdm["velocities/h-dot-fps"] * FT
            h = min(fdm[w] for w in _MAIN_AGL) * FT + lead * hdot  # main wheels, lead_s ahead
            if not state["flare"] and h < flare:
                state["flare"] = True
                state["tau"] = flare / (-hdot - sink)  # from the glide's sink
            if state["contact"] is None and any(fdm[w] for w in _WOW[1:]):
                q0 = fdm["velocities/q-rad_sec"]
                state["contact"] = [t, fdm["attitude/theta-rad"], q0]
                if a["ground_spoilers"]:  # deployed on the main wheels' contact
                    fdm["fcs/spoiler-cmd-norm"] = 1.0
                pilot.pitch_from(fdm["fcs/elevator-cmd-norm"], q0)
            state["nose"] = state["nose"] or (state["contact"] is not None and fdm[_WOW[0]])
            if state["nose"]:  # on all wheels: the stick released
                fdm["fcs/elevator-cmd-norm"] = pilot.elevator0
            elif state["contact"] is not None:  # the nose lowered at the derotation rate
                t_c, theta_c, q0 = state["contact"]
                s = min((t - t_c) / ramp, 1.0)
                q_c = q0 + (-derotate - q0) * 0.5 * (1.0 - np.cos(np.pi * s))
                state["contact"][1] = theta_c + q_c * dt
                pilot.pitch(theta_c, q_c)
            elif state["flare"]:
                _all(fdm, "fcs/throttle-cmd-norm", 0.0)
                tau = state["tau"]
                hdot_c = -(max(h, 0.0) / tau + sink)
                pilot.climb(a["gains"]["flare"], hdot_c, -hdot / tau)

    return law


def fly_logged(
    aircraft: str,
    manoeuvre: str | None = None,
    duration: float | None = None,
    rate: float = 120.0,
) -> tuple[AircraftMotion, FlightLog]:
    """Fly a manoeuvre in JSBSim; the motion at the pilot's head and the flight's log.

    Parameters
    ----------
    aircraft : str
        One of :data:`AIRCRAFT` ("f16", "737"), loaded from the installed jsbsim package.
    manoeuvre : str, optional
        "doublet" (elevator doublet in cruise), "turn" (a level coordinated turn, in and out),
        "takeoff" (roll and rotation), "touchdown" (flare and landing); default
        :data:`DEFAULT_MANOEUVRE`.
    duration : float, optional
        Recorded time [s]; default the manoeuvre's (:data:`MANOEUVRES`).
    rate : float
        Integration and recording rate [Hz] (JSBSim's step is 1 / rate).

    Returns
    -------
    (AircraftMotion, FlightLog)
        The motion in the pilot's frame (``source`` names the aircraft, manoeuvre, properties
        and version), and the flight's other quantities at the same samples.
    """
    manoeuvre = DEFAULT_MANOEUVRE if manoeuvre is None else manoeuvre
    if aircraft not in AIRCRAFT:
        raise ValueError(f"unknown aircraft {aircraft!r}: expected one of {', '.join(AIRCRAFT)}")
    if manoeuvre not in MANOEUVRES:
        raise ValueError(
            f"unknown manoeuvre {manoeuvre!r}: expected one of {', '.join(MANOEUVRES)}"
        )
    if not (np.isfinite(rate) and rate >= 20.0):
        raise ValueError(f"rate must be >= 20 Hz, got {rate}")
    if duration is None:
        duration = MANOEUVRES[manoeuvre] or AIRCRAFT[aircraft]["takeoff_s"]
    if not (np.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration must be > 0 s, got {duration}")
    jsbsim = _import_jsbsim()
    with _quiet():
        fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
        fdm.set_debug_level(0)
        fdm.load_model(aircraft)
        fdm.disable_output()  # c172x and others would write a CSV log into the working directory
        fdm.set_dt(1.0 / rate)
        _set_up(fdm, jsbsim, aircraft, manoeuvre)
    law = _law(fdm, aircraft, manoeuvre, 1.0 / rate)
    names = [f"accelerations/a-pilot-{a}-ft_sec2" for a in "xyz"] + [
        f"velocities/{a}-rad_sec" for a in "pqr"
    ]
    names += [f"attitude/{a}-rad" for a in ("phi", "theta", "psi")]
    logged = [p for _, p, _ in LOG_PROPERTIES] + list(_VELOCITY + _EYE + _CG + _WOW + _MAIN_AGL)
    n = round(duration * rate) + 1
    rec = np.empty((n, len(names)))
    log = np.empty((n, len(logged)))
    for k in range(n):
        if k:
            fdm.run()
        law(k / rate)
        rec[k] = [fdm[p] for p in names]
        log[k] = [fdm[p] for p in logged]
    return _motion(rec, rate, aircraft, manoeuvre, jsbsim.__version__, names), _log(log, rate)


def _motion(rec, rate, aircraft, manoeuvre, version, names) -> AircraftMotion:
    t = np.arange(rec.shape[0]) / rate
    att = rec[:, 6:9].copy()
    att[:, 2] = np.unwrap(att[:, 2])
    return AircraftMotion(
        t,
        body_to_pilot(rec[:, :3] * FT),
        body_to_pilot(rec[:, 3:6]),
        att,
        source={
            "aircraft": aircraft,
            "manoeuvre": manoeuvre,
            "jsbsim": version,
            "rate_hz": rate,
            "properties": ", ".join(names),
        },
    )


def _log(log, rate) -> FlightLog:
    m = len(LOG_PROPERTIES)
    fields = {name: log[:, i] * s for i, (name, _, s) in enumerate(LOG_PROPERTIES)}
    eye_s, cg_s = log[:, m + 3 : m + 6], log[:, m + 6 : m + 9]  # structural: x aft, z up [in]
    d = (eye_s - cg_s) * 0.0254
    return FlightLog(
        t=np.arange(log.shape[0]) / rate,
        velocity_ned=log[:, m : m + 3] * FT,
        eye=np.column_stack([-d[:, 0], d[:, 1], -d[:, 2]]),
        on_ground=log[:, m + 9 : m + 12] > 0.5,
        wheels=log[:, m + 12 : m + 14].min(axis=1) * FT,
        **fields,
    )


def fly(
    aircraft: str,
    manoeuvre: str | None = None,
    duration: float | None = None,
    rate: float = 120.0,
) -> AircraftMotion:
    """Fly a manoeuvre in JSBSim and record the motion at the pilot's head.

    Parameters
    ----------
    aircraft : str
        One of :data:`AIRCRAFT` ("f16", "737"), loaded from the installed jsbsim package.
    manoeuvre : str, optional
        "doublet", "turn", "takeoff" or "touchdown" (:func:`fly_logged`); default
        :data:`DEFAULT_MANOEUVRE`.
    duration : float, optional
        Recorded time [s]; default the manoeuvre's (:data:`MANOEUVRES`).
    rate : float
        Integration and recording rate [Hz] (JSBSim's step is 1 / rate).

    Returns
    -------
    AircraftMotion
        In the pilot's frame; ``source`` names the aircraft, manoeuvre, properties and version.
    """
    return fly_logged(aircraft, manoeuvre, duration, rate)[0]
