"""What the pilot's vestibular system perceives: otolith and semicircular-canal models, thresholds.

Transfer functions, s the Laplace variable, with the constants used in motion-cueing work (the
same values, attributed to Murgovski's Chalmers thesis "Vehicle modelling and washout filter
tuning for the Chalmers Vehicle Simulator", are in the open code ZiGaMi/StewardPlatformEvaluation,
human_perception.py; docs/cueing.md lists the sources). They live in the C++ core
(cpp/include/hexapilot/vestibular.hpp) and are read here from ``_core``:

- Otoliths, perceived over actual specific force, every axis:
  H_oto(s) = K (1 + tau_a s) / ((1 + tau_L s)(1 + tau_S s)) (Young and Meiry). Static gain K;
  a zero at 1/tau_a and poles at 1/tau_L, 1/tau_S rad/s.
- Semicircular canals, perceived over actual angular velocity, per axis (roll, pitch, yaw):
  H_scc(s) = T_L T_a s^2 / ((1 + T_L s)(1 + T_S s)(1 + T_a s)), T_L per axis, T_a the
  adaptation. Zero static gain, a pass band of gain about 1 between 1/T_L and 1/T_S.

Both are simulated as cascades of first-order sections, each discretised by the bilinear
(Tustin) transform at the series' step, started in steady state for the first sample (the
pilot has felt the initial motion for long): the pipeline's perception stage in C++
(vestibular.hpp's ``TustinSection`` and ``Perception``), which runs each section as
``scipy.signal.lfilter`` does from ``lfilter_zi`` times its first input.
"""

from __future__ import annotations

import numpy as np

from hexapilot import _core

#: Young and Meiry's otolith model: K [-], tau_a, tau_L, tau_S [s] (vestibular.hpp).
OTOLITH = dict(_core.OTOLITH)
#: Semicircular canals: T_L per axis (roll, pitch, yaw) [s], T_S, T_a [s] (vestibular.hpp).
CANAL = dict(_core.CANAL)
#: Channels of a perceived series: specific force x, y, z, then rates roll, pitch, yaw.
CHANNELS = tuple(_core.CHANNELS)
#: Perception thresholds per channel (x, y, z [m/s^2], roll, pitch, yaw [rad/s]): the mean
#: thresholds for detecting the direction of a whole-body motion with a cosine-bell velocity
#: profile, measured in the dark. Translation: 0.063, 0.057, 0.154 m/s^2 along the body's x, y, z
#: (3 s stimuli, 67 % correct; Benson, Spencer and Stott 1986, Aviat. Space Environ. Med.
#: 57(11):1088-1096). Rotation: 2.04, 2.07, 1.5 deg/s about x, y, z (3.3 s stimuli, 75 % correct;
#: Benson, Hutt and Brown 1989, Aviat. Space Environ. Med. 60(3):205-213). Thresholds rise with
#: the stimulus' duration (about 6 dB a decade for yaw, same paper): these are for short cues.
#: The values are vestibular.hpp's ``kThresholds``.
THRESHOLDS = np.array(_core.THRESHOLDS, dtype=float)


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
    return _core.perceive(dt, f, w)
