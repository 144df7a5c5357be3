"""What the pilot's vestibular system perceives: otolith and semicircular-canal models, thresholds.

Transfer functions, s the Laplace variable, with the constants used in motion-cueing work (the
same values, attributed to Murgovski's Chalmers thesis "Vehicle modelling and washout filter
tuning for the Chalmers Vehicle Simulator", are in the open code ZiGaMi/StewardPlatformEvaluation,
human_perception.py; docs/cueing.md lists the sources):

- Otoliths, perceived over actual specific force, every axis:
  H_oto(s) = K (1 + tau_a s) / ((1 + tau_L s)(1 + tau_S s)), K = 0.4, tau_a = 13.2 s,
  tau_L = 5.33 s, tau_S = 0.66 s (Young and Meiry). Static gain K; a zero at 1/tau_a and
  poles at 1/tau_L, 1/tau_S rad/s.
- Semicircular canals, perceived over actual angular velocity, per axis:
  H_scc(s) = T_L T_a s^2 / ((1 + T_L s)(1 + T_S s)(1 + T_a s)), T_L = 6.1 s (roll),
  5.3 s (pitch), 10.2 s (yaw), T_S = 0.1 s, T_a = 30 s (adaptation). Zero static gain, a
  pass band of gain about 1 between 1/T_L and 1/T_S.

Both are simulated as cascades of first-order sections, each discretised by the bilinear
(Tustin) transform at the series' step, started in steady state for the first sample (the
pilot has felt the initial motion for long).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

#: Young and Meiry's otolith model.
OTOLITH = {"K": 0.4, "tau_a": 13.2, "tau_L": 5.33, "tau_S": 0.66}
#: Semicircular canals: T_L per axis (roll, pitch, yaw) [s], T_S, T_a [s].
CANAL = {"T_L": (6.1, 5.3, 10.2), "T_S": 0.1, "T_a": 30.0}
#: Channels of a perceived series: specific force x, y, z, then rates roll, pitch, yaw.
CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
#: Perception thresholds per channel (x, y, z [m/s^2], roll, pitch, yaw [rad/s]): the mean
#: thresholds for detecting the direction of a whole-body motion with a cosine-bell velocity
#: profile, measured in the dark. Translation: 0.063, 0.057, 0.154 m/s^2 along the body's x, y, z
#: (3 s stimuli, 67 % correct; Benson, Spencer and Stott 1986, Aviat. Space Environ. Med.
#: 57(11):1088-1096). Rotation: 2.04, 2.07, 1.5 deg/s about x, y, z (3.3 s stimuli, 75 % correct;
#: Benson, Hutt and Brown 1989, Aviat. Space Environ. Med. 60(3):205-213). Thresholds rise with
#: the stimulus' duration (about 6 dB a decade for yaw, same paper): these are for short cues.
THRESHOLDS = np.array([0.063, 0.057, 0.154, *np.radians([2.04, 2.07, 1.5])])


def otolith_transfer_function() -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of H_oto in descending powers of s, for every axis."""
    o = OTOLITH
    num = o["K"] * np.array([o["tau_a"], 1.0])
    den = np.polymul([o["tau_L"], 1.0], [o["tau_S"], 1.0])
    return num, den


def canal_transfer_function(axis: int) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of H_scc for axis 0 (roll), 1 (pitch) or 2 (yaw), descending powers of s."""
    T_L, T_S, T_a = CANAL["T_L"][axis], CANAL["T_S"], CANAL["T_a"]
    num = np.array([T_L * T_a, 0.0, 0.0])
    den = np.polymul(np.polymul([T_L, 1.0], [T_S, 1.0]), [T_a, 1.0])
    return num, den


def _sections_otolith():
    o = OTOLITH
    # K (1 + tau_a s) / (1 + tau_L s) times 1 / (1 + tau_S s)
    return [
        ((o["K"] * o["tau_a"], o["K"]), (o["tau_L"], 1.0)),
        ((0.0, 1.0), (o["tau_S"], 1.0)),
    ]


def _sections_canal(axis: int):
    T_L, T_S, T_a = CANAL["T_L"][axis], CANAL["T_S"], CANAL["T_a"]
    # T_L s / (1 + T_L s) times T_a s / (1 + T_a s) times 1 / (1 + T_S s)
    return [
        ((T_L, 0.0), (T_L, 1.0)),
        ((T_a, 0.0), (T_a, 1.0)),
        ((0.0, 1.0), (T_S, 1.0)),
    ]


def _filter(sections, x: np.ndarray, dt: float) -> np.ndarray:
    """Cascade of first-order sections (b1 s + b0) / (a1 s + a0), bilinear at dt, from steady state."""
    y = x
    for (b1, b0), (a1, a0) in sections:
        c = 2.0 / dt
        b = np.array([b1 * c + b0, -b1 * c + b0])
        a = np.array([a1 * c + a0, -a1 * c + a0])
        zi = signal.lfilter_zi(b, a) * y[0]
        y, _ = signal.lfilter(b, a, y, zi=zi)
    return y


def _step(t: np.ndarray) -> float:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("t must be a 1-D array of at least two times")
    d = np.diff(t)
    dt = float(np.mean(d))
    if not (dt > 0.0) or np.max(np.abs(d - dt)) > 1e-6 * dt:
        raise ValueError("t must be evenly spaced and increasing (resample first)")
    return dt


def perceive(t, specific_force, angular_velocity) -> tuple[np.ndarray, np.ndarray]:
    """Apply the otolith and canal models to series in the pilot's frame.

    Parameters
    ----------
    t : array_like (N,)
        Evenly spaced times [s].
    specific_force : array_like (N, 3)
        Specific force at the head [m/s^2].
    angular_velocity : array_like (N, 3)
        Angular velocity (roll, pitch, yaw) [rad/s].

    Returns
    -------
    perceived_force : ndarray (N, 3)
        H_oto applied per axis [m/s^2 scaled by the otolith gain: K f in steady state].
    perceived_rate : ndarray (N, 3)
        H_scc applied per axis [rad/s].
    """
    dt = _step(t)
    f = np.asarray(specific_force, dtype=float)
    w = np.asarray(angular_velocity, dtype=float)
    n = np.asarray(t).size
    for name, a in (("specific_force", f), ("angular_velocity", w)):
        if a.shape != (n, 3):
            raise ValueError(f"{name} must have shape ({n}, 3), got {a.shape}")
    pf = np.column_stack([_filter(_sections_otolith(), f[:, i], dt) for i in range(3)])
    pw = np.column_stack([_filter(_sections_canal(i), w[:, i], dt) for i in range(3)])
    return pf, pw
