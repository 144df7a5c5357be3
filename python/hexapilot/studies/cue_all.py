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
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hexapilot.cueing.chain import cue, default_washout, workspace_ranges
from hexapilot.cueing.flight import AIRCRAFT, MANOEUVRES
from hexapilot.cueing.metrics import metrics_summary
from hexapilot.cueing.motion import AircraftMotion
from hexapilot.cueing.perception import CHANNELS
from hexapilot.genes import washout_unit

__all__ = [
    "CSV_HEADER",
    "QUICK",
    "SETTINGS_SCENARIO",
    "CueAllRow",
    "CueAllSummary",
    "compare_all",
    "csv_rows",
    "record_all",
    "render_markdown",
    "shipped_manoeuvres",
]

SETTINGS_SCENARIO = "cue_several"
"""The shipped cueing scenario whose genes, controller, step, head, torque limit and [tuning]
(population, generations, seed: the full settings) ``cue-all`` uses; every ``cue_*.toml``
shares them."""

QUICK = {"duration": None, "dt": 0.002, "population": 8, "generations": 4}
"""``--quick``: the whole manoeuvres at a 2 ms step (instead of 1 ms), a GA of 8 individuals over 4
generations (32 s measured on 2 cores for 8 manoeuvres on 2 platforms)."""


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
    """

    manoeuvre: str
    platform: str
    default: dict
    tuned: dict
    tuned_genes: dict
    evaluations: int
    verdict: str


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
                r = cue(motion, washout=w, controller=c, **common)
                out[label] = metrics_summary(r.status, r.metrics)
            rows.append(
                CueAllRow(
                    manoeuvre=name,
                    platform=pname,
                    default=out["default"],
                    tuned=out["tuned"],
                    tuned_genes=dict(zip(genes, map(float, result.best_genes))),
                    evaluations=int(result.evaluations),
                    verdict=verdict(out["default"]["cost"], out["tuned"]["cost"]),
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
    lines += [
        "",
        "Files: `cue_all.csv` (these numbers, one line per case), `cue_all.json` (the summary), "
        "`motions/` (the manoeuvres as flown).",
        "",
    ]
    return "\n".join(lines)
