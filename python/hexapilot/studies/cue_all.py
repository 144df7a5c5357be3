"""Default against tuned cueing for every shipped manoeuvre on every platform preset
(``hexapilot cue-all``, docs/cueing.md "Default and tuned, every manoeuvre").

Compute first, render second: :func:`compare_all` records nothing, it takes the manoeuvres
(:func:`record_all` flies them once each) and returns a :class:`CueAllSummary` of numbers; per
manoeuvre and platform, the preset's default washout (:func:`~hexapilot.cueing.default_washout`)
and a washout tuned by the GA (:func:`hexapilot.tuning.tune` on a
:class:`~hexapilot.tuning.cueing.CueingProblem` of that manoeuvre alone) are both run through
:func:`~hexapilot.cueing.cue`, with verdicts by
:func:`hexapilot.studies.cueing_tune.verdict`. :func:`render_markdown` and :func:`csv_rows` render it, and
:func:`hexapilot.plots.cueing.plot_costs` draws it.

The genes, controller, step and full GA settings are those of the shipped cueing scenarios
(:data:`SETTINGS_SCENARIO`); :data:`QUICK` makes a run of about half a minute.

With an ``MPCWashout`` (``hexapilot cue-all --mpc``) every row adds two runs of the
model-predictive washout, the aircraft's future held constant (what a real-time computer knows)
and the recorded future (look-ahead, an upper bound), and the goals of the model-predictive
cueing computed against the tuned classical washout (:func:`mpc_goals`; docs/cueing.md,
"Model-predictive cueing").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hexapilot.cueing.chain import cue, default_washout, workspace_ranges
from hexapilot.cueing.flight import AIRCRAFT, MANOEUVRES
from hexapilot.cueing.metrics import POSE_AXES, metrics_summary
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.cueing.perception import CHANNELS
from hexapilot.genes import washout_unit

__all__ = [
    "CSV_HEADER",
    "MPC_CASES",
    "MPC_COST_RATIO",
    "MPC_CSV_HEADER",
    "MPC_RANGE_USE",
    "MPC_SMALL_ERROR",
    "QUICK",
    "SETTINGS_SCENARIO",
    "CueAllRow",
    "CueAllSummary",
    "compare_all",
    "csv_rows",
    "mpc_cases",
    "mpc_csv_rows",
    "mpc_goals",
    "record_all",
    "render_markdown",
    "render_mpc_markdown",
    "shipped_manoeuvres",
]

SETTINGS_SCENARIO = "cue_several"
"""The shipped cueing scenario whose genes, controller, step, head, torque limit and [tuning]
(population, generations, seed: the full settings) ``cue-all`` uses; every ``cue_*.toml``
shares them."""

QUICK = {"duration": None, "dt": 0.002, "population": 8, "generations": 4}
"""``--quick``: the whole manoeuvres at a 2 ms step (instead of 1 ms), a GA of 8 individuals over 4
generations (32 s measured on 2 cores for 8 manoeuvres on 2 platforms)."""


MPC_COST_RATIO = 0.6
"""The model-predictive goal on the cost: at most this many times the tuned classical's."""
MPC_RANGE_USE = 0.7
"""... with the limiting pose axis using at least this share of its range ..."""
MPC_SMALL_ERROR = 0.5
"""... or, where less suffices, every channel's RMS perceived error below this [thresholds]."""


def shipped_manoeuvres() -> list[str]:
    """Every shipped manoeuvre, ``"aircraft/manoeuvre"``, aircraft by aircraft."""
    return [f"{a}/{m}" for a in sorted(AIRCRAFT) for m in MANOEUVRES]


def record_all(
    folder: Path, names: Sequence[str] | None = None, duration: float | None = None
) -> dict[str, AircraftMotion]:
    """Fly each manoeuvre once (JSBSim) into ``folder`` and read it back.

    Parameters
    ----------
    folder : Path
        Where the motion CSVs go (:func:`hexapilot.studies.cueing_tune.record_manoeuvres`).
    names : sequence of str, optional
        ``"aircraft/manoeuvre"`` names; default :func:`shipped_manoeuvres`.
    duration : float, optional
        Recorded time of every manoeuvre [s] (default each one's).

    Returns
    -------
    dict
        Name -> AircraftMotion.
    """
    from hexapilot.studies.cueing_tune import record_manoeuvres

    return record_manoeuvres(shipped_manoeuvres() if names is None else names, folder, duration)


@dataclass
class CueAllRow:
    """One manoeuvre on one platform: default against tuned.

    Attributes
    ----------
    manoeuvre, platform : str
        The manoeuvre's name and the platform preset's.
    default, tuned : dict
        Metrics of :func:`~hexapilot.cueing.cue` with the default and the tuned washout,
        reduced by :func:`hexapilot.cueing.metrics.metrics_summary`: "status", "cost",
        "rms_error_per_channel" and "false_cue_time_per_channel" (per channel of
        :data:`~hexapilot.cueing.CHANNELS`, thresholds and s), "workspace_used" (largest
        share of a pose range, -), and the reductions over the channels.
    tuned_genes : dict
        Gene name -> tuned value (SI units).
    evaluations : int
        Cost evaluations of the GA.
    verdict : str
        "yes" or "no" (:func:`hexapilot.studies.cueing_tune.verdict`).
    mpc, mpc_lookahead : dict or None
        With an MPCWashout: the same metrics of the model-predictive washout, the aircraft's
        future held constant and recorded (look-ahead), each with "limiting_axis" (the pose
        axis of the largest share) and "mpc" (its solve counters); else None.
    goals : dict or None
        With an MPCWashout: :func:`mpc_goals` of the row.
    """

    manoeuvre: str
    platform: str
    default: dict
    tuned: dict
    tuned_genes: dict
    evaluations: int
    verdict: str
    mpc: dict | None = None
    mpc_lookahead: dict | None = None
    goals: dict | None = None


def _summary(r) -> dict:
    out = metrics_summary(r.status, r.metrics)
    out["limiting_axis"] = POSE_AXES[int(max(range(6), key=lambda i: r.metrics.workspace_used[i]))]
    if "mpc" in r.settings:
        out["mpc"] = r.settings["mpc"]
    return out


def mpc_cases(motion: AircraftMotion, mpc, **common) -> dict[str, dict]:
    """The model-predictive washout on one manoeuvre, held and look-ahead.

    Parameters
    ----------
    motion : AircraftMotion
    mpc : MPCWashout
        Its ``lookahead`` is set False and True for the two runs.
    **common
        :func:`~hexapilot.cueing.cue`'s other arguments (platform, dt, head, ...).

    Returns
    -------
    dict
        "mpc" and "mpc_lookahead": the runs' metrics (as :class:`CueAllRow` describes them).
    """
    out = {}
    for key, ahead in (("mpc", False), ("mpc_lookahead", True)):
        w = mpc.copy()
        w.lookahead = ahead
        out[key] = _summary(cue(motion, washout=w, **common))
    return out


def _ratio_goal(mpc_cost: float, tuned_cost: float) -> str:
    if not (math.isfinite(mpc_cost) and math.isfinite(tuned_cost)):
        return "no"
    return "yes" if mpc_cost <= MPC_COST_RATIO * tuned_cost else "no"


def mpc_goals(tuned: dict, mpc: dict, mpc_lookahead: dict) -> dict:
    """The goals of model-predictive cueing on one manoeuvre and platform, computed.

    - "cost": the MPC's cost (future held constant) at most :data:`MPC_COST_RATIO` times the
      tuned classical washout's ("cost_lookahead": the same with the recorded future);
    - "range": the limiting pose axis using at least :data:`MPC_RANGE_USE` of its range, or
      every channel's RMS perceived error below :data:`MPC_SMALL_ERROR` thresholds;
    - "workspace": neither MPC run left the workspace (both ended "ok").

    Each "yes" or "no"; "cost_ratio" is the MPC's cost over the tuned classical's.

    Parameters
    ----------
    tuned, mpc, mpc_lookahead : dict
        The metrics of the tuned classical washout and of the two MPC runs (:class:`CueAllRow`).
    """
    small = all(e < MPC_SMALL_ERROR for e in mpc["rms_error_per_channel"])
    ratio = (
        mpc["cost"] / tuned["cost"]
        if math.isfinite(mpc["cost"]) and math.isfinite(tuned["cost"]) and tuned["cost"] > 0
        else math.nan
    )
    return {
        "cost": _ratio_goal(mpc["cost"], tuned["cost"]),
        "cost_lookahead": _ratio_goal(mpc_lookahead["cost"], tuned["cost"]),
        "cost_ratio": ratio,
        "range": "yes" if mpc["workspace_used"] >= MPC_RANGE_USE or small else "no",
        "workspace": "yes" if mpc["status"] == "ok" and mpc_lookahead["status"] == "ok" else "no",
    }


@dataclass
class CueAllSummary:
    """What ``cue-all`` computed: one :class:`CueAllRow` per manoeuvre and platform.

    Attributes
    ----------
    rows : list of CueAllRow
        Manoeuvre by manoeuvre, platform by platform.
    settings : dict
        dt [s], population, generations, seed, genes, the scenario the settings come from.
    criterion : str
        The verdict's criterion in words.
    platforms : list of str
        The platform presets, in the order of the rows and the figure's panels.
    """

    rows: list[CueAllRow]
    settings: dict
    criterion: str
    platforms: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """The summary as plain data (for JSON)."""
        return {
            "criterion": self.criterion,
            "settings": self.settings,
            "platforms": self.platforms,
            "rows": [vars(r) for r in self.rows],
        }


def compare_all(
    motions: Mapping[str, AircraftMotion],
    platforms: Sequence[str] = ("prototype", "full_scale"),
    *,
    population: int | None = None,
    generations: int | None = None,
    seed: int | None = None,
    dt: float | None = None,
    scenario: Any = None,
    threads: int | None = None,
    progress: bool = False,
    mpc: Any = None,
) -> CueAllSummary:
    """Default and tuned cueing for every manoeuvre on every platform, as numbers.

    Parameters
    ----------
    motions : mapping name -> AircraftMotion
        The manoeuvres (:func:`record_all`), each tuned on alone.
    platforms : sequence of str
        Platform preset names (``Platform.preset_names``); each with its default washout.
    population, generations, seed : int, optional
        The GA's settings; default the scenario's [tuning] (the full settings).
    dt : float, optional
        Step of the washout and the loop [s]; default the scenario's.
    scenario : Scenario, optional
        Where the genes, controller, head, torque limit and defaults come from; default the
        shipped :data:`SETTINGS_SCENARIO`.
    threads : int, optional
        Evaluation threads (None: all cores).
    progress : bool
        Show the GA's progress bars.
    mpc : MPCWashout, optional
        Add the model-predictive washout's two runs and the goals to every row
        (:func:`mpc_cases`, :func:`mpc_goals`).

    Returns
    -------
    CueAllSummary
    """
    from hexapilot._core import Platform
    from hexapilot.scenario import MAX_POPULATION, load_scenario
    from hexapilot.studies.cueing_tune import IMPROVEMENT, verdict
    from hexapilot.tuning import tune
    from hexapilot.tuning.cueing import CueingProblem

    sc = load_scenario(SETTINGS_SCENARIO) if scenario is None else scenario
    cfg = sc.cueing
    population = sc.tuning.population if population is None else int(population)
    generations = sc.tuning.generations if generations is None else int(generations)
    seed = sc.tuning.seed if seed is None else int(seed)
    dt = sc.dt if dt is None else float(dt)
    if not 2 <= population <= MAX_POPULATION:
        raise ValueError(
            f"population: must be in [2, {MAX_POPULATION}] (the scenarios' cap, "
            f"HEXAPILOT_MAX_POPULATION), got {population}"
        )
    if generations < 0:
        raise ValueError(f"generations: must be >= 0, got {generations}")
    for p in platforms:
        if p not in Platform.preset_names:
            raise ValueError(
                f"platform: unknown preset {p!r}; expected one of {list(Platform.preset_names)}"
            )
    rows = []
    genes: tuple[str, ...] = ()
    for name, motion in motions.items():
        for pname in platforms:
            platform = Platform.preset(pname)
            problem = CueingProblem(
                motions={name: motion},
                genes=cfg.genes,
                washout=default_washout(platform),
                platform=platform,
                controller=sc.controller,
                controller_genes=sc.genes,
                bounds=cfg.bounds,
                dt=dt,
                hold=sc.hold,
                head=cfg.head,
                torque_limit=sc.torque_limit,
                threads=threads,
            )
            genes = problem.gene_names
            result = tune(
                problem,
                population=population,
                generations=generations,
                seed=seed,
                progress=progress,
            )
            common = dict(
                platform=platform,
                dt=dt,
                head=problem.head,
                hold=sc.hold,
                torque_limit=sc.torque_limit,
                ranges=workspace_ranges(platform),
            )
            out = {}
            for label, g in (("default", None), ("tuned", result.best_genes)):
                w = default_washout(platform) if g is None else problem.washout_for(g)
                c = None if g is None else problem.controller_for(g)
                out[label] = _summary(cue(motion, washout=w, controller=c, **common))
            extra = {}
            if mpc is not None:
                extra = mpc_cases(motion, mpc, **common)  # the default row's controller
                extra["goals"] = mpc_goals(out["tuned"], extra["mpc"], extra["mpc_lookahead"])
            rows.append(
                CueAllRow(
                    manoeuvre=name,
                    platform=pname,
                    default=out["default"],
                    tuned=out["tuned"],
                    tuned_genes=dict(zip(genes, map(float, result.best_genes))),
                    evaluations=int(result.evaluations),
                    verdict=verdict(out["default"]["cost"], out["tuned"]["cost"]),
                    **extra,
                )
            )
    return CueAllSummary(
        rows=rows,
        settings={
            "scenario": sc.name,
            "dt": dt,
            "population": population,
            "generations": generations,
            "seed": seed,
            "genes": list(genes),
        },
        criterion=(
            f"yes: the tuned cost is finite and at most {1 - IMPROVEMENT:g} times the default's "
            "(or the default failed)"
        ),
        platforms=list(platforms),
    )


def _gene_heading(name: str) -> str:
    """A tuned gene's column heading with its unit: ``"tilt_limit_pitch [rad]"``."""
    unit = washout_unit(name)
    return f"{name} [{unit}]" if unit and unit != "-" else name


def _num(v: float) -> str:
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    if isinstance(v, float) and math.isnan(v):
        return "-"
    return f"{v:.4g}"


CSV_HEADER = (
    ["manoeuvre", "platform", "case", "status", "cost"]
    + [f"rms_error_{c} [thresholds]" for c in CHANNELS]
    + [f"false_cue_time_{c} [s]" for c in CHANNELS]
    + ["workspace_used [-]", "verdict"]
)
"""Columns of ``cue_all.csv``: one line per manoeuvre, platform and case (default, tuned)."""


def csv_rows(summary: CueAllSummary) -> list[list]:
    """The lines of ``cue_all.csv`` (:data:`CSV_HEADER`).

    Parameters
    ----------
    summary : CueAllSummary
        As :func:`compare_all` returns.
    """
    out = []
    for r in summary.rows:
        for case in ("default", "tuned"):
            m = getattr(r, case)
            out.append(
                [r.manoeuvre, r.platform, case, m["status"], m["cost"]]
                + m["rms_error_per_channel"]
                + m["false_cue_time_per_channel"]
                + [m["workspace_used"], r.verdict]
            )
    return out


MPC_CASES = ("default", "tuned", "mpc", "mpc_lookahead")
"""The four washouts of a row with the MPC, in the table's order."""

MPC_CSV_HEADER = (
    ["manoeuvre", "platform", "case", "status", "cost"]
    + [f"rms_error_{c} [thresholds]" for c in CHANNELS]
    + ["workspace_used [-]", "limiting_axis", "goal_cost", "goal_range", "goal_workspace"]
)
"""Columns of ``cue_all_mpc.csv`` (``--mpc``): one line per manoeuvre, platform and case
(:data:`MPC_CASES`); the goals (:func:`mpc_goals`) on every line of the row."""


def mpc_csv_rows(summary: CueAllSummary) -> list[list]:
    """The lines of ``cue_all_mpc.csv`` (:data:`MPC_CSV_HEADER`); none without the MPC.

    Parameters
    ----------
    summary : CueAllSummary
        As :func:`compare_all` returns.
    """
    out = []
    for r in summary.rows:
        if r.goals is None:
            continue
        g = r.goals
        for case in MPC_CASES:
            m = getattr(r, case)
            out.append(
                [r.manoeuvre, r.platform, case, m["status"], m["cost"]]
                + m["rms_error_per_channel"]
                + [m["workspace_used"], m["limiting_axis"]]
                + [g["cost"], g["range"], g["workspace"]]
            )
    return out


def render_mpc_markdown(summary: CueAllSummary) -> list[str]:
    """The model-predictive section of REPORT.md: the comparison table, the goals and the
    per-channel errors (no lines without the MPC).

    Parameters
    ----------
    summary : CueAllSummary
        As :func:`compare_all` returns.
    """
    rows = [r for r in summary.rows if r.goals is not None]
    if not rows:
        return []
    lines = [
        "## Model-predictive cueing against the classical washout",
        "",
        "Cost per washout: the preset's classical default, the classical tuned by the GA above, "
        "the MPC with the aircraft's future held constant (what a real-time computer knows) and "
        "with the recorded future (look-ahead, an upper bound). Goals, computed: cost, the MPC's "
        f"cost at most {MPC_COST_RATIO:g} x the tuned classical's (look-ahead's in brackets); "
        f"range, the MPC's limiting pose axis using at least {100 * MPC_RANGE_USE:g} % of its "
        f"range, or every channel's RMS perceived error below {MPC_SMALL_ERROR:g} threshold; "
        "workspace, neither MPC run leaving the workspace.",
        "",
        "| manoeuvre | platform | classical default | classical tuned | MPC | MPC look-ahead "
        "| MPC / tuned | MPC's limiting axis (share) | status (MPC / look-ahead) "
        "| cost goal | range goal | workspace goal |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        g, m, a = r.goals, r.mpc, r.mpc_lookahead
        lines.append(
            f"| {r.manoeuvre} | {r.platform} | {_num(r.default['cost'])} | "
            f"{_num(r.tuned['cost'])} | {_num(m['cost'])} | {_num(a['cost'])} | "
            f"{_num(g['cost_ratio'])} | {m['limiting_axis']} ({_num(m['workspace_used'])}) | "
            f"{m['status']} / {a['status']} | {g['cost']} ({g['cost_lookahead']}) | "
            f"{g['range']} | {g['workspace']} |"
        )
    n = len(rows)
    met = {k: sum(r.goals[k] == "yes" for r in rows) for k in ("cost", "range", "workspace")}
    lines += [
        "",
        f"Goals met: cost on {met['cost']} of {n}, range on {met['range']} of {n}, workspace on "
        f"{met['workspace']} of {n}.",
        "",
        "| manoeuvre | platform | channel | RMS error [thresholds]: classical default | "
        "classical tuned | MPC | MPC look-ahead |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        for i, ch in enumerate(CHANNELS):
            lines.append(
                f"| {r.manoeuvre} | {r.platform} | {ch} | "
                + " | ".join(_num(getattr(r, c)["rms_error_per_channel"][i]) for c in MPC_CASES)
                + " |"
            )
    lines.append("")
    return lines


def render_markdown(summary: CueAllSummary, figure: str | None = None) -> str:
    """REPORT.md of ``cue-all``, from the summary alone.

    Parameters
    ----------
    summary : CueAllSummary
        As :func:`compare_all` returns.
    figure : str, optional
        The file name of the cost figure to show (:func:`hexapilot.plots.cueing.plot_costs`).
    """
    s = summary.settings
    lines = [
        "# Cueing: default against tuned, every manoeuvre, every platform",
        "",
        f"Per manoeuvre and platform, the preset's default washout against one tuned by the GA "
        f"on that manoeuvre alone (population {s['population']}, {s['generations']} "
        f"generations, seed {s['seed']}; genes {', '.join(s['genes'])}; dt = {s['dt']:g} s; "
        f"settings of the scenario {s['scenario']}). Costs and metrics by `cue()` "
        '(docs/cueing.md, "Metrics and the cost"; lower is better).',
        "",
        f"Verdict (better?): {summary.criterion}.",
        "",
        "| manoeuvre | platform | default cost | tuned cost | change | status (default / tuned) "
        "| workspace used (default / tuned) | better? |",
        "| --- | --- | ---: | ---: | ---: | --- | --- | --- |",
    ]
    for r in summary.rows:
        d, t = r.default, r.tuned
        ok = math.isfinite(d["cost"]) and math.isfinite(t["cost"]) and d["cost"] > 0
        change = f"{100 * (t['cost'] - d['cost']) / d['cost']:+.1f} %" if ok else "-"
        lines.append(
            f"| {r.manoeuvre} | {r.platform} | {_num(d['cost'])} | {_num(t['cost'])} | {change} "
            f"| {d['status']} / {t['status']} | {_num(d['workspace_used'])} / "
            f"{_num(t['workspace_used'])} | {r.verdict} |"
        )
    n_yes = sum(r.verdict == "yes" for r in summary.rows)
    lines += ["", f"Better on {n_yes} of {len(summary.rows)} cases.", ""]
    if figure:
        lines += [f"![default and tuned cost]({figure})", ""]
    lines += [
        "## Per perceived channel",
        "",
        "| manoeuvre | platform | channel | RMS error, default [thresholds] | tuned | "
        "false-cue time, default [s] | tuned |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for r in summary.rows:
        for i, ch in enumerate(CHANNELS):
            lines.append(
                f"| {r.manoeuvre} | {r.platform} | {ch} | "
                f"{_num(r.default['rms_error_per_channel'][i])} | "
                f"{_num(r.tuned['rms_error_per_channel'][i])} | "
                f"{_num(r.default['false_cue_time_per_channel'][i])} | "
                f"{_num(r.tuned['false_cue_time_per_channel'][i])} |"
            )
    lines += [
        "",
        "## Tuned parameters",
        "",
        "| manoeuvre | platform | " + " | ".join(_gene_heading(g) for g in s["genes"]) + " |",
        "| --- | --- |" + " ---: |" * len(s["genes"]),
    ]
    for r in summary.rows:
        lines.append(
            f"| {r.manoeuvre} | {r.platform} | "
            + " | ".join(_num(r.tuned_genes[g]) for g in s["genes"])
            + " |"
        )
    lines += [""] + render_mpc_markdown(summary)
    mpc_file = (
        ", `cue_all_mpc.csv` (the model-predictive comparison)"
        if any(r.goals is not None for r in summary.rows)
        else ""
    )
    lines += [
        "Files: `cue_all.csv` (these numbers, one line per case), `cue_all.json` (the summary)"
        f"{mpc_file}, `motions/` (the manoeuvres as flown).",
        "",
    ]
    return "\n".join(lines)
