"""The model-predictive washout's columns of ``hexapilot cue-all --mpc`` without the GA: on every
shipped manoeuvre and both presets, the classical default, the MPC with the aircraft's future held
constant and with the recorded future (look-ahead), each through ``cue()`` at the scenario's step.

The tuned classical column (and so the cost goal, at most 0.6 x the tuned classical's) needs the
GA: ``hexapilot cue-all --mpc`` computes it. What this prints is what the MPC's defaults do on
their own: cost, the limiting pose axis and its share, the largest RMS perceived error per
channel, the solves, the status; and the range goal (the limiting axis at least 70 % of its
range, or every channel's RMS error under half a threshold) and the workspace goal computed.

Usage::

    python bench/bench_mpc_goals.py                      # 8 manoeuvres x 2 presets
    python bench/bench_mpc_goals.py --manoeuvres f16/doublet --set horizon_steps=20
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from hexapilot import _core
from hexapilot import cueing as cu
from hexapilot.cueing.perception import CHANNELS
from hexapilot.studies import cue_all


def _mpc(settings) -> _core.MPCWashout:
    mpc = _core.MPCWashout()
    for item in settings:
        name, _, value = item.partition("=")
        setattr(mpc, name, type(getattr(mpc, name))(float(value)))
    return mpc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manoeuvres", nargs="+", help="aircraft/manoeuvre (default all shipped)")
    ap.add_argument("--platform", nargs="+", default=list(_core.Platform.preset_names))
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--dt", type=float, default=0.001)
    args = ap.parse_args(argv)
    mpc = _mpc(args.set)
    names = args.manoeuvres or cue_all.shipped_manoeuvres()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; MPC {mpc!r}")
    head = (
        "| manoeuvre | platform | classical default | MPC | MPC look-ahead | limiting axis "
        "(share) | max RMS error [thr] (channel) | solves (failed) | status | range | workspace |"
    )
    print(head + "\n" + "| --- " * 11 + "|")
    with tempfile.TemporaryDirectory() as tmp:
        motions = cue_all.record_all(Path(tmp), names)
        for name, motion in motions.items():
            for pname in args.platform:
                platform = _core.Platform.preset(pname)
                t0 = time.process_time()
                common = dict(platform=platform, dt=args.dt)
                d = cu.cue(motion, **common)
                c = cue_all.mpc_cases(motion, mpc, **common)
                m, a = c["mpc"], c["mpc_lookahead"]
                g = cue_all.mpc_goals(m, m, a)  # the range and workspace goals need no GA
                e = m["rms_error_per_channel"]
                worst = max(range(6), key=lambda i: e[i])
                print(
                    f"| {name} | {pname} | {d.metrics.cost:.4g} | {m['cost']:.4g} | "
                    f"{a['cost']:.4g} | {m['limiting_axis']} ({m['workspace_used']:.2f}) | "
                    f"{e[worst]:.3g} ({CHANNELS[worst]}) | {m['mpc']['solves']} "
                    f"({m['mpc']['solver_failures']}) | {m['status']} / {a['status']} | "
                    f"{g['range']} | {g['workspace']} |  cpu {time.process_time() - t0:.1f} s",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
