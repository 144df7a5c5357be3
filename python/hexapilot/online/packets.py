"""The motion computer's packets in Python (docs/online.md, "The protocol"): the command
stream's decoder, and encoders of the two input packets (hexapilot's own and FlightGear's
native FDM, version 24) for tests and for ``hexapilot send``.

The layouts are written here with :mod:`struct` and numpy dtypes from the documented tables,
independently of the C++ parser they are tested against; the names of states, faults, envelope
limits and packet reasons are the C++ core's (``_core``).
"""

from __future__ import annotations

import struct

import numpy as np

from hexapilot import _core

__all__ = [
    "COMMAND_DTYPE",
    "COMMAND_SIZE",
    "FGNETFDM_SIZE",
    "FLAGS",
    "FT",
    "HOST_COMMANDS",
    "HOST_MODES",
    "HOST_PACKET_SIZE",
    "body_rates_to_euler_rates",
    "decode_command",
    "decode_commands",
    "encode_fgnetfdm",
    "encode_host_packet",
    "fgnetfdm_from_motion",
]

FT = 0.3048  # m per ft

#: hexapilot's input packet, version 1: magic, version, mode, command, seq, flags, time, 12 doubles.
_HOST = struct.Struct("<4sHBBIId12d")
HOST_PACKET_SIZE = _HOST.size  # 120
HOST_MAGIC = b"HXPI"
HOST_VERSION = 1
#: Mode and command codes of the input packet.
HOST_MODES = {"none": 0, "mda": 1, "dof": 2}
HOST_COMMANDS = {None: 0, "none": 0, "engage": 1, "park": 2, "reset": 3}

#: FlightGear's FGNetFDM, version 24 (net_fdm.hxx of FlightGear and JSBSim), big-endian: every
#: field in order, so that a packet is built whole. FG_MAX_ENGINES = 4, FG_MAX_WHEELS = 3,
#: FG_MAX_TANKS = 4.
_FG_FIELDS = (
    [("version", "I"), ("padding", "I"), ("longitude", "d"), ("latitude", "d"), ("altitude", "d")]
    + [(n, "f") for n in ("agl", "phi", "theta", "psi", "alpha", "beta")]
    + [(n, "f") for n in ("phidot", "thetadot", "psidot", "vcas", "climb_rate")]
    + [(n, "f") for n in ("v_north", "v_east", "v_down")]
    + [(n, "f") for n in ("v_wind_body_north", "v_wind_body_east", "v_wind_body_down")]
    + [(n, "f") for n in ("A_X_pilot", "A_Y_pilot", "A_Z_pilot", "stall_warning", "slip_deg")]
    + [("num_engines", "I"), ("eng_state", "4I")]
    + [(n, "4f") for n in ("rpm", "fuel_flow", "fuel_px", "egt", "cht", "mp_osi", "tit")]
    + [(n, "4f") for n in ("oil_temp", "oil_px")]
    + [("num_tanks", "I"), ("fuel_quantity", "4f"), ("num_wheels", "I"), ("wow", "3I")]
    + [(n, "3f") for n in ("gear_pos", "gear_steer", "gear_compression")]
    + [("cur_time", "I"), ("warp", "i"), ("visibility", "f")]
    + [
        (n, "f")
        for n in (
            "elevator",
            "elevator_trim_tab",
            "left_flap",
            "right_flap",
            "left_aileron",
            "right_aileron",
            "rudder",
            "nose_wheel",
            "speedbrake",
            "spoilers",
        )
    ]
)
_FG = struct.Struct(">" + "".join(f for _, f in _FG_FIELDS))
FGNETFDM_SIZE = _FG.size  # 408
FGNETFDM_VERSION = 24

#: The command packet, version 1 (little-endian, 608 bytes).
_VEC6 = ("crank_angle", "crank_rate", "torque", "pose_command", "pose", "pose_rate")
_VEC3 = (
    "cue_force",
    "cue_rate",
    "aircraft_force",
    "aircraft_rate",
    "platform_force",
    "platform_rate",
    "perceived_aircraft_force",
    "perceived_aircraft_rate",
    "perceived_platform_force",
    "perceived_platform_rate",
)
COMMAND_DTYPE = np.dtype(
    [
        ("magic", "S4"),
        ("version", "<u2"),
        ("state", "u1"),
        ("flags", "u1"),
        ("seq", "<u4"),
        ("input_seq", "<u4"),
        ("fault", "u1"),
        ("limit", "u1"),
        ("reserved", "V6"),
        ("time", "<f8"),
    ]
    + [(n, "<f8", (6,)) for n in _VEC6]
    + [("crank_angle_measured", "<f8", (6,))]
    + [(n, "<f8", (3,)) for n in _VEC3]
)
COMMAND_SIZE = COMMAND_DTYPE.itemsize  # 608
COMMAND_MAGIC = b"HXPC"
COMMAND_VERSION = 1
#: The command's flag bits.
FLAGS = {"limited": 1, "host_fresh": 2, "saturated": 4, "dof": 8, "measured": 16}


def _vector(x, n: int, name: str) -> np.ndarray:
    a = np.zeros(n) if x is None else np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (n,):
        raise ValueError(f"{name} must have {n} values, got shape {np.shape(x)}")
    return a


def encode_host_packet(
    seq: int,
    time: float,
    mode: str = "mda",
    command: str | None = None,
    force=None,
    rate=None,
    pose=None,
    pose_rate=None,
) -> bytes:
    """hexapilot's input packet (120 bytes, little-endian).

    Parameters
    ----------
    seq : int
        Sequence number, 0 .. 2^32 - 1 (it must increase; it wraps).
    time : float
        The host's time of the sample [s].
    mode : {"mda", "dof", "none"}
        MDA: the aircraft's motion at the pilot's head; DOF: a platform pose; none: a command
        only.
    command : {None, "engage", "park", "reset"}
        A request to the computer.
    force : array_like (3,), optional
        MDA: specific force at the head, pilot's frame (x forward, y left, z up) [m/s^2].
    rate : array_like (3,), optional
        MDA: angular velocity there (roll, pitch, yaw) [rad/s].
    pose : array_like (6,), optional
        DOF: [X Y Z theta phi psi] relative to neutral [m, rad].
    pose_rate : array_like (6,), optional
        DOF: its rate [m/s, rad/s].

    Returns
    -------
    bytes
    """
    if mode not in HOST_MODES:
        raise ValueError(f"mode must be one of {', '.join(HOST_MODES)}, got {mode!r}")
    if command not in HOST_COMMANDS:
        raise ValueError(f"command must be engage, park, reset or None, got {command!r}")
    if not (0 <= int(seq) < 2**32):
        raise ValueError(f"seq must be in 0 .. 2^32 - 1, got {seq}")
    if mode == "dof":
        body = np.concatenate([_vector(pose, 6, "pose"), _vector(pose_rate, 6, "pose_rate")])
    elif mode == "mda":
        body = np.concatenate([_vector(force, 3, "force"), _vector(rate, 3, "rate"), np.zeros(6)])
    else:
        body = np.zeros(12)
    return _HOST.pack(
        HOST_MAGIC,
        HOST_VERSION,
        HOST_MODES[mode],
        HOST_COMMANDS[command],
        int(seq),
        0,
        float(time),
        *body.tolist(),
    )


def encode_fgnetfdm(**fields) -> bytes:
    """FlightGear's native FDM packet, version 24 (408 bytes, big-endian).

    Parameters
    ----------
    **fields
        Any FGNetFDM field by its net_fdm.hxx name, in FlightGear's units: ``phi``, ``theta``,
        ``psi`` [rad], ``phidot``, ``thetadot``, ``psidot`` (Euler-angle rates) [rad/s],
        ``A_X_pilot``, ``A_Y_pilot``, ``A_Z_pilot`` (body axes x forward, y right, z down)
        [ft/s^2], and the rest; array fields take sequences. Missing fields are zero;
        ``version`` is 24 unless given.

    Returns
    -------
    bytes
    """
    names = {n for n, _ in _FG_FIELDS}
    unknown = sorted(set(fields) - names)
    if unknown:
        raise ValueError(f"unknown FGNetFDM field(s): {', '.join(unknown)}")
    values = []
    for name, fmt in _FG_FIELDS:
        count = int(fmt[:-1]) if len(fmt) > 1 else 1
        default = FGNETFDM_VERSION if name == "version" else [0] * count if count > 1 else 0
        v = fields.get(name, default)
        vs = list(np.atleast_1d(v)) if count > 1 else [v]
        if len(vs) != count:
            raise ValueError(f"FGNetFDM field {name} takes {count} values, got {len(vs)}")
        values += [int(x) if fmt[-1] in "Ii" else float(x) for x in vs]
    return _FG.pack(*values)


def body_rates_to_euler_rates(rate_body, attitude) -> np.ndarray:
    """Euler-angle rates (phidot, thetadot, psidot) from body rates (p, q, r) and the attitude.

    phidot = p + (q sin phi + r cos phi) tan theta, thetadot = q cos phi - r sin phi,
    psidot = (q sin phi + r cos phi) / cos theta (Stevens and Lewis, Eq. 1.4-4).

    Parameters
    ----------
    rate_body : array_like (3,) or (N, 3)
        p, q, r in aircraft body axes (x forward, y right, z down) [rad/s].
    attitude : array_like (3,) or (N, 3)
        phi, theta, psi [rad].

    Returns
    -------
    ndarray, the shape of rate_body [rad/s]
    """
    w = np.asarray(rate_body, dtype=float)
    a = np.broadcast_to(np.asarray(attitude, dtype=float), w.shape)
    p, q, r = w[..., 0], w[..., 1], w[..., 2]
    sf, cf = np.sin(a[..., 0]), np.cos(a[..., 0])
    tt, ct = np.tan(a[..., 1]), np.cos(a[..., 1])
    return np.stack([p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct], axis=-1)


def fgnetfdm_from_motion(force, rate, attitude=None) -> bytes:
    """The FlightGear packet of one sample of an aircraft's motion at the pilot's head.

    Parameters
    ----------
    force : array_like (3,)
        Specific force, pilot's frame (x forward, y left, z up) [m/s^2].
    rate : array_like (3,)
        Angular velocity, pilot's frame [rad/s].
    attitude : array_like (3,), optional
        phi, theta, psi [rad]; default level (the Euler rates then equal the body rates).

    Returns
    -------
    bytes
    """
    f = _vector(force, 3, "force")
    w = _vector(rate, 3, "rate")
    att = _vector(attitude, 3, "attitude")
    body_f = f * np.array([1.0, -1.0, -1.0]) / FT  # pilot's frame -> body axes, ft/s^2
    body_w = w * np.array([1.0, -1.0, -1.0])
    euler_rate = body_rates_to_euler_rates(body_w, att)
    return encode_fgnetfdm(
        phi=att[0],
        theta=att[1],
        psi=att[2],
        phidot=euler_rate[0],
        thetadot=euler_rate[1],
        psidot=euler_rate[2],
        A_X_pilot=body_f[0],
        A_Y_pilot=body_f[1],
        A_Z_pilot=body_f[2],
    )


def _named(table, code: int, what: str) -> str:
    if not (0 <= code < len(table)):
        raise ValueError(f"command packet: {what} code {code} is not one of 0..{len(table) - 1}")
    return table[code]


def _record(r) -> dict:
    states, faults, limits = _core.MOTION_STATES, _core.FAULT_CAUSES, _core.ENVELOPE_LIMITS
    d = {
        "seq": int(r["seq"]),
        "time": float(r["time"]),
        "state": _named(states, int(r["state"]), "state"),
        "fault": None if r["fault"] == 0 else _named(faults, int(r["fault"]), "fault"),
        "limit": None if r["limit"] == 0 else _named(limits, int(r["limit"]), "limit"),
        "input_seq": int(r["input_seq"]),
        "flags": {k: bool(int(r["flags"]) & b) for k, b in FLAGS.items()},
    }
    for name in (*_VEC6, "crank_angle_measured", *_VEC3):
        d[name] = np.array(r[name], dtype=float)
    return d


def decode_commands(data: bytes) -> np.ndarray:
    """Many command packets back to back (a recorded commands.bin) as a structured array.

    Parameters
    ----------
    data : bytes
        A whole number of packets (a trailing partial one, as a killed recording may end, is
        dropped).

    Returns
    -------
    ndarray of :data:`COMMAND_DTYPE`, one row per packet
    """
    n = len(data) // COMMAND_SIZE
    a = np.frombuffer(data[: n * COMMAND_SIZE], dtype=COMMAND_DTYPE)
    bad = np.flatnonzero((a["magic"] != COMMAND_MAGIC) | (a["version"] != COMMAND_VERSION))
    if bad.size:
        raise ValueError(f"command packet {bad[0]} has a wrong magic or version")
    return a


def decode_command(data: bytes) -> dict:
    """One command packet (the stream ``hexapilot serve --send`` emits, one per tick).

    Parameters
    ----------
    data : bytes
        The datagram.

    Returns
    -------
    dict
        ``seq`` (the tick), ``time`` [s], ``state`` (one of "settled", "engaging", "engaged",
        "parking", "fault"), ``fault`` and ``limit`` (names or None), ``input_seq`` (host
        samples accepted so far), ``flags`` (dict of bools), and arrays: ``crank_angle``,
        ``crank_rate``, ``torque``, ``pose_command``, ``pose`` (achieved), ``pose_rate``,
        ``crank_angle_measured`` (6,) and the motion at the head ``cue_force``, ``cue_rate``,
        ``aircraft_force``, ``aircraft_rate``, ``platform_force``, ``platform_rate`` and the
        ``perceived_*`` of both (3,), SI units.

    Raises
    ------
    ValueError
        A datagram of the wrong size, magic or version, or an unknown state code.
    """
    data = bytes(data)
    if len(data) != COMMAND_SIZE:
        raise ValueError(f"a command packet has {COMMAND_SIZE} bytes, got {len(data)}")
    return _record(decode_commands(data)[0])
