"""What the shipped paths and manoeuvres ask of each leg: the needs behind docs/mechanism.md's "Limits".

For every shipped path scenario (its plant and its reference, tracked exactly: inverse dynamics
of u_d, u_d_dot, u_d_ddot; and the default CTC's closed loop from rest at home, with its start
transient) and, unless ``--no-manoeuvres``, every shipped JSBSim manoeuvre cued on both presets
with their defaults, prints the extremes over the run of the crank angle beta [deg], the crank
rate [rad/s], the rod ends' misalignments [deg] and the crank torque [N m]. The raw values are
read back from ``Platform.leg_margins`` (fraction times limit) and from inverse kinematics.

    python tools/derive_limits.py [--no-manoeuvres]
"""

from __future__ import annotations

import argparse

import numpy as np

import hexapilot as hp

PATHS = ("path1", "path2", "path3", "step", "twist", "pilot", "robustness")


def needs(platform, u, u_dot, tau) -> dict:
    """Extremes over the samples (rows of u, u_dot, tau, each (N, 6)) of what each leg uses."""
    lim = platform.limits
    beta = np.array([platform.inverse_kinematics(x)[6:12] for x in u])
    m = [platform.leg_margins(x, t, v) for x, v, t in zip(u, u_dot, tau)]
    return {
        "beta_min_deg": np.degrees(beta.min()),
        "beta_max_deg": np.degrees(beta.max()),
        "rate_max": max(g.crank_rate.max() for g in m) * lim.crank_rate_max,
        "rod_crank_deg": np.degrees(max(g.rod_angle_crank.max() for g in m) * lim.rod_angle_max),
        "rod_platform_deg": np.degrees(
            max(g.rod_angle_platform.max() for g in m) * lim.rod_angle_max
        ),
        "torque_max": max(g.torque.max() for g in m) * lim.torque_max,
    }


def path_rows(dt: float = 1e-3):
    """(label, needs) for each shipped path scenario: the reference, then the closed loop."""
    from hexapilot.scenario import load_scenario

    for name in PATHS:
        sc = load_scenario(name)
        plant, traj = sc.make_plant(), sc.make_trajectory()
        t = np.arange(0.0, sc.t_span + 0.5 * dt, dt)
        u, u_dot, u_ddot = traj.evaluate(t)
        tau = np.array([plant.inverse_dynamics(*row) for row in zip(u, u_dot, u_ddot)])
        yield f"{name} reference", needs(plant, u, u_dot, tau)
        ctc = hp.CTC(plant, [60.0] * 6, [900.0] * 6)
        r = hp.simulate(plant, ctc, traj, t_span=sc.t_span, dt=dt)
        yield f"{name} CTC loop ({r.status})", needs(plant, r.u, r.u_dot, r.tau)


def manoeuvre_rows():
    """(label, needs) for each shipped manoeuvre cued on each preset with its defaults."""
    from hexapilot import cueing as cu

    motions = {(a, m): cu.fly(a, m) for a in cu.AIRCRAFT for m in cu.MANOEUVRES}
    for name in hp.Platform.preset_names:
        p = hp.Platform.preset(name)
        ranges = cu.workspace_ranges(p)
        for (a, m), motion in motions.items():
            r = cu.cue(motion, platform=p, ranges=ranges)
            yield f"{name} {a}/{m} ({r.status})", needs(p, r.u, r.u_dot, r.tau)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-manoeuvres", action="store_true", help="paths only (no JSBSim)")
    args = ap.parse_args(argv)
    rows = list(path_rows()) + ([] if args.no_manoeuvres else list(manoeuvre_rows()))
    keys = list(rows[0][1])
    print("| run | " + " | ".join(keys) + " |")
    print("| --- |" + " ---: |" * len(keys))
    for label, n in rows:
        print(f"| {label} | " + " | ".join(f"{n[k]:.4g}" for k in keys) + " |")


if __name__ == "__main__":
    main()
