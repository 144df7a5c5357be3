"""An independent NumPy model of the cueing chain: washout, loop, head motion, perception, metrics.

This module keeps the cueing chain written the plain way, over whole series: the classical
washout transcribed to plain Python floats from its definition (docs/cueing.md, "The classical
washout"; the discretisation of cpp/include/hexapilot/washout.hpp), the closed loop run by
``hexapilot.simulate`` on the washout's sampled reference, then the specific force and angular
velocity at the head, the otolith and canal models (bilinear first-order sections run by
``scipy.signal.lfilter`` from ``lfilter_zi`` times the first sample) and the metrics, all in
NumPy over the series. It shares no code with the C++ pipeline that ``hexapilot.cueing.cue`` runs
except the closed loop itself (whose physics tests/reference/numpy_reference.py checks), and
serves as the reference that the pipeline is held to (``tests/python/test_pipeline.py``).

:func:`cue_reference` returns a dict with every series and metric of a ``CueingResult``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

import hexapilot as hp
from hexapilot import _core
from hexapilot.cueing.metrics import POSE_AXES
from hexapilot.cueing.perception import CANAL, OTOLITH, THRESHOLDS

# --- The classical washout, sample by sample --------------------------------------------------


def washout_reference(w, home, g, h, force, rate) -> dict:
    """The classical washout (docs/cueing.md) over n samples at step h, in plain Python floats.

    The per-sample recursion of its definition, every axis written out: scale and limit; the
    translational third-order high-pass of a_in = R_p f~ - g e_z; tilt coordination (low-pass,
    target by asin, critically damped servo with its rate limit); the rotational high-pass of
    the Euler-angle rates E^-1 R_p w~ (its derivative over [t_k, t_k+1) from the next sample);
    every channel a double integrator of an acceleration held over the step.

    Parameters
    ----------
    w : ClassicalWashout
    home : (6,) neutral pose; g : gravity [m/s^2]; h : step [s]
    force, rate : (n, 3) specific force [m/s^2] and angular velocity [rad/s], pilot's frame,
        at t_k = k h.

    Returns
    -------
    dict of u, u_dot, u_ddot (n, 6), force_scaled (n, 3), tilt_target, tilt, tilt_rate (n, 2).
    """
    sin, cos, asin, sqrt, copysign = math.sin, math.cos, math.asin, math.sqrt, math.copysign
    F = np.asarray(force, dtype=float).tolist()
    W = np.asarray(rate, dtype=float).tolist()
    n = len(F)
    X0, Y0, Z0, TH0, PH0, PS0 = (float(x) for x in home)
    sfx, sfy, sfz = (float(x) for x in w.force_scale)
    lfx, lfy, lfz = (float(x) for x in w.force_limit)
    swx, swy, swz = (float(x) for x in w.rate_scale)
    lwx, lwy, lwz = (float(x) for x in w.rate_limit)
    wn, ze, wb = list(w.hp_frequency), list(w.hp_damping), list(w.hp_break)
    # den(s) = (s^2 + 2 zeta w_n s + w_n^2)(s + w_b) = s^3 + d2 s^2 + d1 s + d0 per axis.
    d2 = [2.0 * ze[i] * wn[i] + wb[i] for i in range(3)]
    d1 = [wn[i] * wn[i] + 2.0 * ze[i] * wn[i] * wb[i] for i in range(3)]
    d0 = [wn[i] * wn[i] * wb[i] for i in range(3)]
    # Rotational high-pass per Euler angle theta, phi, psi <- pilot axis pitch, roll, yaw.
    rw, rz = list(w.rot_frequency), list(w.rot_damping)
    r1 = [2.0 * rz[a] * rw[a] for a in (1, 0, 2)]
    r0 = [rw[a] * rw[a] for a in (1, 0, 2)]
    lw, lz = w.tilt_frequency, w.tilt_damping
    t_lim, tr_lim = w.tilt_limit, w.tilt_rate_limit
    k_r = 1.0 / w.tilt_servo_time
    k_th = 0.25 * k_r  # critically damped servo s^2 + k_r s + k_r k_th
    s_lim = sin(t_lim)

    def clamp(x, lim):
        return -lim if x < -lim else (lim if x > lim else x)

    def scaled(k):
        fx, fy, fz = F[k]
        return clamp(sfx * fx, lfx), clamp(sfy * fy, lfy), g + clamp(sfz * (fz - g), lfz)

    def scaled_rate(k):
        x, y, z = W[k]
        return clamp(swx * x, lwx), clamp(swy * y, lwy), clamp(swz * z, lwz)

    def target(x, x_dot, sign):
        r = x / g
        if r >= s_lim or r <= -s_lim:
            return sign * copysign(t_lim, r), 0.0
        return sign * asin(r), sign * x_dot / sqrt(g * g - x * x)

    def rotation(th, ph, ps):
        ct, st, cf, sf, cp, sp = cos(th), sin(th), cos(ph), sin(ph), cos(ps), sin(ps)
        # Ry(theta) Rx(phi) by columns a0 = (ct, 0, -st), a1, a2; then times Rz(psi).
        a1x, a1y, a1z = st * sf, cf, ct * sf
        a2x, a2y, a2z = st * cf, -sf, ct * cf
        R = (
            (cp * ct + sp * a1x, cp * a1x - sp * ct, a2x),
            (sp * a1y, cp * a1y, a2y),
            (-cp * st + sp * a1z, cp * a1z + sp * st, a2z),
        )
        # omega = E beta_dot: columns e_y, Ry e_x = a0, Ry Rx e_z = a2.
        E = ((0.0, ct, a2x), (1.0, 0.0, a2y), (0.0, -st, a2z))
        return R, E

    def mul(M, v):
        return (
            M[0][0] * v[0] + M[0][1] * v[1] + M[0][2] * v[2],
            M[1][0] * v[0] + M[1][1] * v[1] + M[1][2] * v[2],
            M[2][0] * v[0] + M[2][1] * v[1] + M[2][2] * v[2],
        )

    def solve(M, b):  # Cramer's rule
        (a, bb, c), (d, e, f), (gg, hh, i) = M
        A, B, C = e * i - f * hh, f * gg - d * i, d * hh - e * gg
        det = a * A + bb * B + c * C
        x = (b[0] * A + bb * (f * b[2] - b[1] * i) + c * (b[1] * hh - e * b[2])) / det
        y = (a * (b[1] * i - f * b[2]) + b[0] * B + c * (d * b[2] - b[1] * gg)) / det
        z = (a * (e * b[2] - b[1] * hh) + bb * (b[1] * gg - d * b[2]) + b[0] * C) / det
        return x, y, z

    # Steady state for the first sample: the low-pass at its input, the tilt at its target, the
    # translational channel's acceleration zero, the rotational channel at rest.
    f0 = scaled(0)
    lx, lxd = [f0[0], f0[1]], [0.0, 0.0]
    tilt = [target(lx[0], 0.0, -1.0)[0], target(lx[1], 0.0, 1.0)[0]]
    tilt_dot = [0.0, 0.0]
    hb, hb_dot = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    R, _ = rotation(TH0 + tilt[0], PH0 + tilt[1], PS0)
    Rf = mul(R, f0)
    z = [Rf[0] / d0[0], Rf[1] / d0[1], (Rf[2] - g) / d0[2]]
    p, v = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    hh = h * h

    U, UD, UDD, FS, TT, TI, TR = [], [], [], [], [], [], []
    w_next = scaled_rate(0)
    for k in range(n):
        th, ph, ps = TH0 + tilt[0] + hb[0], PH0 + tilt[1] + hb[1], PS0 + hb[2]
        R, E = rotation(th, ph, ps)
        fk = f0 if k == 0 else scaled(k)
        wk = w_next
        last = k + 1 == n
        if not last:
            w_next = scaled_rate(k + 1)
        Rf = mul(R, fk)
        a = [
            Rf[i] - (g if i == 2 else 0.0) - d2[i] * v[i] - d1[i] * p[i] - d0[i] * z[i]
            for i in range(3)
        ]
        la, ta, tt, ttd = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        for i in range(2):
            la[i] = lw * lw * (fk[i] - lx[i]) - 2.0 * lz * lw * lxd[i]
            tt[i], ttd[i] = target(lx[i], lxd[i], -1.0 if i == 0 else 1.0)
            r = clamp(ttd[i] + k_th * (tt[i] - tilt[i]), tr_lim)
            ta[i] = k_r * (r - tilt_dot[i])
        if last:
            alpha = (0.0, 0.0, 0.0)
        else:
            dw = ((w_next[0] - wk[0]) / h, (w_next[1] - wk[1]) / h, (w_next[2] - wk[2]) / h)
            alpha = solve(E, mul(R, dw))
        ra = [alpha[j] - r1[j] * hb_dot[j] - r0[j] * hb[j] for j in range(3)]

        U.append((X0 + p[0], Y0 + p[1], Z0 + p[2], th, ph, ps))
        UD.append((v[0], v[1], v[2], tilt_dot[0] + hb_dot[0], tilt_dot[1] + hb_dot[1], hb_dot[2]))
        UDD.append((a[0], a[1], a[2], ta[0] + ra[0], ta[1] + ra[1], ra[2]))
        FS.append(fk)
        TT.append((tt[0], tt[1]))
        TI.append((tilt[0], tilt[1]))
        TR.append((tilt_dot[0], tilt_dot[1]))
        if last:
            break
        # Every double integrator over [t_k, t_k+1), acceleration held: exact integrals.
        for i in range(3):
            z[i] += p[i] * h + 0.5 * v[i] * hh + a[i] * hh * h / 6.0
            p[i] += v[i] * h + 0.5 * a[i] * hh
            v[i] += a[i] * h
            hb[i] += hb_dot[i] * h + 0.5 * ra[i] * hh
            hb_dot[i] += ra[i] * h
        for i in range(2):
            lx[i] += lxd[i] * h + 0.5 * la[i] * hh
            lxd[i] += la[i] * h
            tilt[i] += tilt_dot[i] * h + 0.5 * ta[i] * hh
            tilt_dot[i] += ta[i] * h
    names = ("u", "u_dot", "u_ddot", "force_scaled", "tilt_target", "tilt", "tilt_rate")
    return {k: np.array(x, dtype=float) for k, x in zip(names, (U, UD, UDD, FS, TT, TI, TR))}


# --- Head motion --------------------------------------------------------------------------------

DEFAULT_HEAD = (0.0, 0.0, 0.25)


def _rotations(beta):
    th, ph, ps = beta[:, 0], beta[:, 1], beta[:, 2]
    ct, st, cf, sf, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph), np.cos(ps), np.sin(ps)
    z, o = np.zeros_like(th), np.ones_like(th)
    Ry = np.stack(
        [np.stack([ct, z, st], -1), np.stack([z, o, z], -1), np.stack([-st, z, ct], -1)], -2
    )
    Rx = np.stack(
        [np.stack([o, z, z], -1), np.stack([z, cf, -sf], -1), np.stack([z, sf, cf], -1)], -2
    )
    Rz = np.stack(
        [np.stack([cp, -sp, z], -1), np.stack([sp, cp, z], -1), np.stack([z, z, o], -1)], -2
    )
    Ryx = Ry @ Rx
    return Ryx @ Rz, np.stack([z, o, z], -1), Ry[:, :, 0], Ryx[:, :, 2]


def head_motion(gravity, u, u_dot, u_ddot, head):
    """Specific force and angular velocity at the head, pilot's frame: (N, 3) each."""
    u, ud, udd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (u, u_dot, u_ddot))
    h = np.asarray(head, dtype=float)
    R, e1, e2, e3 = _rotations(u[:, 3:])
    bd, bdd = ud[:, 3:], udd[:, 3:]
    omega = e1 * bd[:, :1] + e2 * bd[:, 1:2] + e3 * bd[:, 2:3]
    w01 = e1 * bd[:, :1]
    w02 = w01 + e2 * bd[:, 1:2]
    alpha = e1 * bdd[:, :1] + e2 * bdd[:, 1:2] + e3 * bdd[:, 2:3]
    alpha += np.cross(w01, e2) * bd[:, 1:2] + np.cross(w02, e3) * bd[:, 2:3]
    r = R @ h
    a = udd[:, :3] + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
    a_minus_g = a + np.array([0.0, 0.0, gravity])
    return np.einsum("nji,nj->ni", R, a_minus_g), np.einsum("nji,nj->ni", R, omega)


# --- Perception ---------------------------------------------------------------------------------


def _sections_otolith():
    o = OTOLITH
    return [((o["K"] * o["tau_a"], o["K"]), (o["tau_L"], 1.0)), ((0.0, 1.0), (o["tau_S"], 1.0))]


def _sections_canal(axis):
    T_L, T_S, T_a = CANAL["T_L"][axis], CANAL["T_S"], CANAL["T_a"]
    return [((T_L, 0.0), (T_L, 1.0)), ((T_a, 0.0), (T_a, 1.0)), ((0.0, 1.0), (T_S, 1.0))]


def _filter(sections, x, dt):
    y = x
    for (b1, b0), (a1, a0) in sections:
        c = 2.0 / dt
        b = np.array([b1 * c + b0, -b1 * c + b0])
        a = np.array([a1 * c + a0, -a1 * c + a0])
        zi = signal.lfilter_zi(b, a) * y[0]
        y, _ = signal.lfilter(b, a, y, zi=zi)
    return y


def perceive(t, f, w):
    """Otolith (per axis of f) and canal (per axis of w) outputs, (N, 3) each."""
    d = np.diff(t)
    dt = float(np.mean(d))
    pf = np.column_stack([_filter(_sections_otolith(), f[:, i], dt) for i in range(3)])
    pw = np.column_stack([_filter(_sections_canal(i), w[:, i], dt) for i in range(3)])
    return pf, pw


# --- Metrics ------------------------------------------------------------------------------------


def _correlation(a, b):
    a, b = a - a.mean(), b - b.mean()
    d = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / d) if d > 1e-300 else 0.0


def cueing_metrics(t, pa, ps, u, home, ranges, tau, ok):
    """rms_error, false_cue_time, correlation, workspace_used, peak_torque (6,) each, duration, cost."""
    t = np.asarray(t)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    rms = np.sqrt(np.mean((ps - pa) ** 2, axis=0)) / THRESHOLDS
    ca, cs = pa - pa[:1], ps - ps[:1]
    felt = np.abs(cs) > THRESHOLDS
    wrong = (np.abs(ca) <= THRESHOLDS) | (np.sign(cs) != np.sign(ca))
    false = (felt & wrong).sum(axis=0) * dt
    corr = np.array(
        [
            _correlation(ps[:, i], pa[:, i]) if np.any(np.abs(ca[:, i]) > THRESHOLDS[i]) else np.nan
            for i in range(6)
        ]
    )
    d = np.asarray(u) - np.asarray(home)
    used = np.maximum(d.max(axis=0) / ranges[:, 1], d.min(axis=0) / ranges[:, 0])
    peak = np.abs(tau).max(axis=0) if len(tau) else np.zeros(6)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    cost = float(np.mean(rms + false / max(duration, dt))) if ok else float("inf")
    return {
        "rms_error": rms,
        "false_cue_time": false,
        "correlation": corr,
        "workspace_used": used,
        "peak_torque": peak,
        "duration": duration,
        "cost": cost,
    }


def workspace_ranges(platform, tol=1e-4):
    """Pure-axis ranges about home (6, 2) by bisection on inverse kinematics (up to 1 m or 1 rad)."""
    home = np.asarray(platform.home_pose, dtype=float)
    out = np.zeros((6, 2))

    def reachable(u):
        try:
            platform.inverse_kinematics(u)
            return True
        except _core.WorkspaceError:
            return False

    for i in range(6):
        for j, sign in enumerate((-1.0, 1.0)):
            lo, hi = 0.0, 1.0
            while hi - lo > tol:
                m = 0.5 * (lo + hi)
                u = home.copy()
                u[i] += sign * m
                lo, hi = (m, hi) if reachable(u) else (lo, m)
            out[i, j] = sign * lo
    return out


def _shares(u_row, home, ranges):
    d = np.asarray(u_row) - home
    return np.where(d >= 0.0, d / ranges[:, 1], d / ranges[:, 0]), d


# --- The chain ----------------------------------------------------------------------------------


def cue_reference(
    platform,
    washout,
    controller,
    f_air,
    w_air,
    dt,
    head=DEFAULT_HEAD,
    hold=True,
    torque_limit=None,
    ranges=None,
) -> dict:
    """The whole chain on samples f_air, w_air (n, 3) at t_k = k dt: every series and metric."""
    home = np.asarray(platform.home_pose, dtype=float)
    ranges = workspace_ranges(platform) if ranges is None else np.asarray(ranges, dtype=float)
    wo = washout_reference(washout, home, platform.gravity, dt, f_air, w_air)
    traj = _core._sampled_trajectory(dt, wo["u"], wo["u_dot"], wo["u_ddot"])
    n_samples = f_air.shape[0]
    res = hp.simulate(
        platform,
        controller,
        traj,
        t_span=(n_samples - 1) * dt,
        dt=dt,
        start=(wo["u"][0], np.zeros(6)),
        hold=hold,
        torque_limit=torque_limit,
    )
    n = res.t.size
    failed_axis, message = None, res.message
    if res.status != "ok":
        k = min(n, n_samples - 1)
        sa, da = _shares(res.u[-1], home, ranges)
        sc, dc = _shares(wo["u"][k], home, ranges)
        i = int(np.argmax(np.maximum(sa, sc)))
        failed_axis = POSE_AXES[i]
        message = (
            f"{res.status} at t = {res.failure_time:.3f} s: {failed_axis} ran out, at {da[i]:+.4g} from home "
            f"({100 * sa[i]:.0f}% of its range) with {dc[i]:+.4g} ({100 * sc[i]:.0f}%) commanded; {res.message}"
        )
    f_pl, w_pl = head_motion(platform.gravity, res.u, res.u_dot, res.u_ddot, head)
    f_a, w_a = f_air[:n], w_air[:n]
    if n >= 2:
        pfa, pwa = perceive(res.t, f_a, w_a)
        pfs, pws = perceive(res.t, f_pl, w_pl)
    else:
        pfa, pwa, pfs, pws = f_a * 0, w_a * 0, f_pl * 0, w_pl * 0
    metrics = cueing_metrics(
        res.t,
        np.hstack([pfa, pwa]),
        np.hstack([pfs, pws]),
        res.u,
        home,
        ranges,
        res.tau,
        res.status == "ok",
    )
    return {
        "status": res.status,
        "failed_axis": failed_axis,
        "message": message,
        "t": res.t,
        "u": res.u,
        "u_dot": res.u_dot,
        "u_ddot": res.u_ddot,
        "u_d": res.u_d,
        "u_d_dot": res.u_d_dot,
        "u_d_ddot": res.u_d_ddot,
        "tau": res.tau,
        "aircraft_force": f_a,
        "aircraft_rate": w_a,
        "platform_force": f_pl,
        "platform_rate": w_pl,
        "perceived_aircraft_force": pfa,
        "perceived_aircraft_rate": pwa,
        "perceived_platform_force": pfs,
        "perceived_platform_rate": pws,
        "tilt": wo["tilt"][:n],
        "tilt_rate": wo["tilt_rate"][:n],
        "tilt_target": wo["tilt_target"][:n],
        "ranges": ranges,
        "metrics": metrics,
    }
