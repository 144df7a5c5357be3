"""Render: the summary's numbers as prose (REPORT.md), the headline and the Markdown tables."""

from __future__ import annotations

import json
import math

from hexapilot.genes import AXES, BASE_CONTROLLERS
from hexapilot.io import jsonable
from hexapilot.paper import PATHS, ROBUST_MASSES
from hexapilot.studies.payload import CRITERION, LABELS
from hexapilot.studies.reproduce.settings import Settings
from hexapilot.studies.runs import paper_table
from hexapilot.tuning import format_comparison

__all__ = [
    "CONTROLLER_LABEL",
    "ENERGY_TOLERANCE",
    "ORDER_FACTOR",
    "TRACKS",
    "headline",
    "report_markdown",
    "table_markdown",
    "tracks",
]

CONTROLLER_LABEL = {"ctc": "CTC", "nct": "NCT"}

TRACKS = CRITERION
"""[m] "Tracks": the run ends ok and its largest position error after the first period is
below this (1 cm, :data:`hexapilot.studies.payload.CRITERION`; path 1's amplitude is 0.1 m)."""

ORDER_FACTOR = 3.0
"""A measured error is of "the same order" as the paper's within this factor either way."""

ENERGY_TOLERANCE = 1e-3
"""The work-energy balance holds when max |W - dE| / max |dE| is below this."""

ADAPTIVE_LATE_ERROR = 1e-3
"""[m] The adaptive CTC's claim on the 5 kg plant: its late error is below this."""


def tracks(rec: dict) -> tuple[bool, float]:
    """Whether a run of the summary tracks (:data:`TRACKS`), and its late error [m].

    Parameters
    ----------
    rec : dict
        A run record of the summary (``status``, ``max_error_after_first_period``).
    """
    late = rec["max_error_after_first_period"]["position_m"]
    ok = rec["status"] == "ok" and math.isfinite(late) and late < TRACKS
    return ok, late


_TRACKS_TEXT = f"late error (max position error after the first period) < {TRACKS * 100:g} cm"


def _fmt(x, spec=".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if not math.isfinite(x):
        return "inf" if x > 0 else "nan"
    return format(x, spec)


def table_markdown(table: dict, controller: str) -> str:
    """Table III or IV as Markdown: the paper's gains beside ours, and their costs.

    Parameters
    ----------
    table : dict
        {"header", "rows"} of the summary's "tables".
    controller : {"ctc", "nct"}
        Which table.
    """
    names = table["header"][2:-2]
    md = [
        f"{paper_table(controller)}: {CONTROLLER_LABEL[controller]} gains, the paper's beside "
        "ours (GA-tuned on the layout of docs/mechanism.md); cost F of Eq. 39 of each gain set "
        "on our mechanism.",
        "",
        "| path | source | " + " | ".join(names) + " | cost (m/s) | status |",
        "| --- | --- | " + " | ".join("---:" for _ in names) + " | ---: | --- |",
    ]
    for r in table["rows"]:
        cells = [_fmt(v, ".4g") for v in r[2:-2]]
        md.append(
            f"| {r[0]} | {r[1]} | " + " | ".join(cells) + f" | {_fmt(r[-2], '.4g')} | {r[-1]} |"
        )
    return "\n".join(md) + "\n"


def headline(s: dict) -> str:
    """The few lines printed at the end of ``reproduce``.

    Parameters
    ----------
    s : dict
        From :func:`hexapilot.studies.reproduce.compute.summarize`.
    """
    r = s["runs"]
    lines = ["headline (max |e| over the run; position m, rotation deg):"]
    for p in PATHS:
        for c in BASE_CONTROLLERS:
            e = r[f"{p}_{c}"]["max_error_all"]
            lines.append(
                f"  {p} {c}: position {e['position_m']:.3g} m, rotation "
                f"{e['rotation_deg']:.3g} deg, cost {r[f'{p}_{c}']['cost']:.4g}"
            )
    we = s["work_energy"]
    lines.append(
        f"  work-energy: max |W - dE| = {we['max_abs_W_minus_dE_J']:.3g} J of "
        f"max |dE| = {we['max_abs_dE_J']:.3g} J"
    )
    return "\n".join(lines)


def _err(s: dict, key: str, which: str = "max_error_all", table: str = "runs") -> tuple:
    """(max position error [m], max rotation error [deg]) of a run of the summary."""
    e = s[table][key][which]
    return e["position_m"], e["rotation_deg"]


def _status(rec: dict) -> str:
    if rec["status"] == "ok":
        return "ok"
    return f"{rec['status']} at t = {rec['failure_time_s']:.3f} s"


def _zdm(s: dict, key: str) -> float:
    """The z axis' delay margin [s] of a tuned controller."""
    return s["delay_margins"][key]["delay_margin_s"][2]


def _verdict(pos, rot, pos_ref, rot_ref):
    def cmp(x, ref):
        if not math.isfinite(x):
            return "failed"
        if x > ORDER_FACTOR * ref:
            return f"larger ({x / ref:.2g} x the paper's)"
        if x < ref / ORDER_FACTOR:
            return f"smaller ({x / ref:.2g} x the paper's)"
        return "same order"

    b = (
        "ours stays at round-off (nothing couples into the angles)"
        if rot < 1e-6
        else cmp(rot, rot_ref)
    )
    return f"position: {cmp(pos, pos_ref)}; rotation: {b}"


_ORDER_TEXT = f"same order: within a factor {ORDER_FACTOR:g} of the paper's"


def _intro(s: dict, st: Settings, meta: dict) -> list[str]:
    """The title and what the run is."""
    L: list[str] = []
    mode = (
        f"quick settings (population {st.population}, {st.generations} generations: far "
        "below Table I's 100 x 100, so the gains are those of a short search)"
        if st.quick or st.population < 100 or st.generations < 100
        else "Table I's settings (population 100, 100 generations)"
    )
    L.append("# hexapilot reproduce: the paper's Section 5 on our mechanism\n")
    L.append(
        f"hexapilot {meta['hexapilot_version']}, seed {st.seed}, {mode}; created "
        f"{meta['created']}. Every number below was measured in this run; the files it "
        "comes from are named. The mechanism is docs/mechanism.md's (the paper gives its "
        "masses and lengths, Table II, but not its joint layout), so the numbers are not "
        "the paper's prototype's; where they differ, the reason is given.\n"
    )
    return L


def _path_claims(s: dict) -> list[str]:
    """The claims rows of paths 1 and 2 (Figs. 6-7)."""
    L: list[str] = []
    p1c, p1n = _err(s, "path1_ctc"), _err(s, "path1_nct")
    p2c, p2n = _err(s, "path2_ctc"), _err(s, "path2_nct")
    after = "max_error_after_first_period"
    p1c_s, p1n_s = _err(s, "path1_ctc", after), _err(s, "path1_nct", after)
    p2c_s, p2n_s = _err(s, "path2_ctc", after), _err(s, "path2_nct", after)
    L.append(
        f"| Path 1 (Fig. 6): max position error ~1e-3 m, rotation ~0.1 deg | 1e-3 m, 0.1 deg | "
        f"CTC {p1c[0]:.2g} m, {p1c[1]:.2g} deg; NCT {p1n[0]:.2g} m, {p1n[1]:.2g} deg (after "
        f"the first period: CTC {p1c_s[0]:.2g} m, NCT {p1n_s[0]:.2g} m) | "
        f"{_ORDER_TEXT} | {_verdict(max(p1c[0], p1n[0]), max(p1c[1], p1n[1]), 1e-3, 0.1)} | "
        "fig6_path1_pose.png, fig9_path1_error.png |"
    )
    L.append(
        f"| Path 2 (Fig. 7): max deviation 1e-3 m and 0.06 deg | 1e-3 m, 0.06 deg | "
        f"CTC {p2c[0]:.2g} m, {p2c[1]:.2g} deg; NCT {p2n[0]:.2g} m, {p2n[1]:.2g} deg (after "
        f"the first period: CTC {p2c_s[0]:.2g} m, NCT {p2n_s[0]:.2g} m) | "
        f"{_ORDER_TEXT} | {_verdict(max(p2c[0], p2n[0]), max(p2c[1], p2n[1]), 1e-3, 0.06)} | "
        "fig7_path2_pose.png |"
    )
    return L


def _gain_claim(s: dict) -> list[str]:
    """The claim row of NCT against CTC gains (Tables III-IV)."""
    L: list[str] = []
    ratio_rows = _ratio_rows(s)
    paper_ratio = [s["gain_ratios"]["paper"][p]["kp"] for p in PATHS]
    smaller = all(row[1] < 1 for row in ratio_rows)
    L.append(
        "| NCT gains smaller than CTC's (Tables III-IV, conclusion 1) | NCT/CTC k_p "
        + ", ".join(f"{x:.2f}" for x in paper_ratio)
        + " (paths 1-3, geometric mean) | NCT/CTC "
        "k_p " + ", ".join(f"{row[1]:.2f}" for row in ratio_rows) + "; control effort "
        "NCT/CTC "
        + ", ".join(f"{row[4]:.2f}" for row in ratio_rows)
        + " | NCT/CTC k_p < 1 on every path | "
        + ("yes" if smaller else "no (not on every path)")
        + " | tableIII_ctc.md, tableIV_nct.md |"
    )
    return L


def _robust_claim(s: dict) -> list[str]:
    """The claim row of Fig. 10: judged by :func:`tracks` from the run's numbers."""
    L: list[str] = []
    rob = s["mass_robustness"]
    n5, c5, rb5 = rob["nct_5kg"], rob["ctc_5kg"], rob["robust_5kg"]
    (ok_n, late_n), (ok_c, late_c), (ok_r, late_r) = tracks(n5), tracks(c5), tracks(rb5)
    if not ok_n:
        answer = "no" + (", but robust-tuned NCT does" if ok_r else "")
    elif ok_c and late_c < late_n:
        answer = "yes, but CTC tracks closer"
    else:
        answer = "yes, and better than CTC"
    L.append(
        f"| NCT tracks path 1 with a 5 kg platform (Fig. 10, model 1.5 kg) | tracks | NCT "
        f"{_status(n5)}, late error {late_n:.2g} m (max z error {n5['max_error']['z_m']:.2g} m); "
        f"CTC {_status(c5)}, {late_c:.2g} m ({c5['max_error']['z_m']:.2g} m); robust-tuned NCT "
        f"{_status(rb5)}, {late_r:.2g} m ({rb5['max_error']['z_m']:.2g} m) | {_TRACKS_TEXT} | "
        f"{answer} | fig10_mass_robustness.png, fig10_mass_robustness_error.png |"
    )
    return L


def _pilot_claim(s: dict) -> list[str]:
    """The claim row of Fig. 12."""
    L: list[str] = []
    pil = s["pilot"]
    pn, pc = pil["runs"]["nominal_nct"], pil["runs"]["nominal_ctc"]
    pan, pac = pil["runs"]["pilot-aware_nct"], pil["runs"]["pilot-aware_ctc"]
    ok_c, _ = tracks(pac)
    ok_n, _ = tracks(pan)
    retuned = ok_c or ok_n
    nominal = tracks(pn)[0] or tracks(pc)[0]
    L.append(
        f"| The controller compensates the pilot (Fig. 12, conclusion 3) | acceptable errors | "
        f"with the pilot (T = {pil['delay_s']:g} s, t_lag = {pil['lag_s']:g} s) the path-1 "
        f"gains fail: CTC {_status(pc)}, NCT {_status(pn)} (z delay margin "
        f"{_zdm(s, 'path1_ctc') * 1e3:.0f} / {_zdm(s, 'path1_nct') * 1e3:.0f} ms); the pilot-aware "
        f"gains run: CTC {_status(pac)}, max z error {pac['max_error']['z_m']:.2g} m; NCT "
        f"{_status(pan)}, {pan['max_error']['z_m']:.2g} m (z delay margin "
        f"{_zdm(s, 'pilot_ctc') * 1e3:.0f} / {_zdm(s, 'pilot_nct') * 1e3:.0f} ms) | "
        f"a controller tracks with the pilot: {_TRACKS_TEXT} | "
        + (
            "yes"
            if nominal
            else "only with retuned, low gains"
            if retuned
            else "no (not even with the pilot-aware gains)"
        )
        + " | fig12_pilot.png |"
    )
    return L


def _energy_claim(s: dict) -> list[str]:
    """The claim row of Fig. 3."""
    L: list[str] = []
    we = s["work_energy"]
    L.append(
        f"| Work-energy balance on the twist (Fig. 3) | negligible difference | max "
        f"abs(W - dE) = {we['max_abs_W_minus_dE_J']:.2g} J against max abs(dE) = "
        f"{we['max_abs_dE_J']:.3g} J (relative {we['relative']:.1e}) | relative < "
        f"{ENERGY_TOLERANCE:g} | {'yes' if we['relative'] < ENERGY_TOLERANCE else 'no'} | "
        "fig3_work_energy.png, "
        "work_energy.csv |"
    )
    return L


def _num(x) -> float:
    """A number of the summary (None from JSON's null: nan; "inf": inf)."""
    return math.nan if x is None else float(x)


def _payload_claims(s: dict) -> list[str]:
    """The claim rows of Fig. 9 and the payload sweep (paper-scale gains, model 1.5 kg)."""
    pay = s.get("payload")
    if not pay:
        return []
    L = [
        f"| {v['claim']} (Fig. 9, 10; payload sweep, Tables III-IV path-1 gains) | holds | "
        f"{v['evidence']} | {v['criterion']} | {'yes' if v['holds'] else 'no'} | "
        "fig9_payload.png, payload_sweep.png, payload.md |"
        for v in pay["verdicts"]
    ]
    a = pay["adaptive_ctc"]
    late, rel = _num(a["late_error_m"]), _num(a["mass_estimate_relative_error"])
    ok = late < ADAPTIVE_LATE_ERROR and rel <= a["tolerance"]
    L.append(
        f"| Adaptive CTC on the {a['plant_mass_kg']:g} kg plant, path 1 (not in the paper; "
        f"docs/adaptive.md) | - | late error {late:.2g} m; mass estimate "
        f"{_num(a['mass_estimate_final_kg']):.4g} kg at the end ({rel:.1%} off), within "
        f"{a['tolerance']:.0%} from t = {_num(a['within_tolerance_from_s']):.2f} s | late error "
        f"< {ADAPTIVE_LATE_ERROR:g} m and the final mass estimate within {a['tolerance']:.0%} "
        f"| {'yes' if ok else 'no'} | mass_estimate.png |"
    )
    return L


def _payload_section(s: dict) -> list[str]:
    """Fig. 9 and the payload sweep: the first failing mass per controller, what a path
    identifies."""
    pay = s.get("payload")
    if not pay:
        return []
    masses = [float(m) for m in pay["masses_kg"]]
    ctrls = pay["controllers"]
    off = ", ".join(f"{_num(x) * 100:g}" for x in pay["com_offset_m"])
    L = ["## Unknown payloads: Fig. 9 and the payload sweep\n"]
    L.append(
        f"Model {pay['model_mass_kg']:g} kg; plant = the 1.5 kg platform plus a payload "
        f"(COM at the origin, or at ({off}) cm); Table III path-1 gains for the CTC-based "
        "laws, Table IV's for NCT (docs/adaptive.md). A controller fails at a mass when its "
        f"late position error (last quarter of the run) reaches {pay['criterion_m'] * 100:g} cm "
        "or the run fails. First failing plant mass (payload.md; payload_sweep.png):\n"
    )
    L.append("| path | COM | " + " | ".join(LABELS[c] for c in ctrls) + " |")
    L.append("| --- | --- |" + " --- |" * len(ctrls))
    for p in pay["paths"]:
        for case in ("centred", "offset"):
            cells = []
            for c in ctrls:
                f = _num(pay["first_failure_kg"][f"{p}_{case}_{c}"])
                if math.isnan(f):
                    cells.append(f"none up to {max(masses):g} kg")
                else:
                    st = pay["status"][f"{p}_{case}_{c}"][masses.index(f)]
                    cells.append(f"{f:g} kg" + ("" if st == "ok" else f" ({st})"))
            com = "origin" if case == "centred" else f"({off}) cm"
            L.append(f"| {p} | {com} | " + " | ".join(cells) + " |")
    L.append("")
    L.append(
        "Fig. 9 (fig9_payload.png) draws path 1's position error of the neuro-fuzzy controller "
        "beside NCT and the adaptive CTC with the plant equal to the model. The neuro-fuzzy "
        "law is our reading of the paper's ref. 26, whose structure is not given "
        "(docs/adaptive.md): a verdict on it says what an adaptive fuzzy compensator can do "
        "on our mechanism, not what ref. 26's did.\n"
    )
    L.append("What each path identifies (the payload regressor along the desired motion):\n")
    for p, e in pay["excitation"].items():
        L.append(
            f"- {p}: excited {', '.join(e['excited']) or 'none'}; not excited "
            f"{', '.join(e['unexcited']) or 'none'} (rank {e['rank']}"
            f"{', independent' if e['combined'] else ', dependent'})."
        )
    L.append("")
    return L


def _differences(s: dict) -> list[str]:
    """Why ours differs from the paper where it does."""
    L: list[str] = []
    land, pil, ratio_rows = s["landscape"], s["pilot"], _ratio_rows(s)
    sp, spc = land["near_5pct_span_paper"], land["near_5pct_span_composite"]
    L.append("")
    L.append("## Why ours differs from the paper where it does\n")
    L.append(
        "- **Layout.** The joint layout is docs/mechanism.md's, chosen to keep the three paths in "
        "the workspace; the paper's prototype (Fig. 1) is not specified. Gains and errors "
        "depend on it through Mbar and Bbar.\n"
        "- **Start at rest.** Every run starts at rest at the home pose while path 1 asks for "
        "z' = 0.1 pi = 0.314 m/s at t = 0 (path 2: x' = 0, y' = 0.0314 m/s). The largest "
        "error is this initial velocity error being caught up, about v0 / (k_v or sqrt(k_p)). "
        "After the first period the error is the sampling error of the held torque, far "
        "smaller (see the 'after the first period' numbers). With the model equal to the "
        "plant, computed torque cancels the dynamics exactly, so the only other error sources "
        "are the hold and the RK4 step.\n"
        "- **The cost of Eq. 39 constrains the gains weakly.** From an initial velocity "
        "error v0, any well-damped response pays about the same integral of |e''|, namely "
        f"|v0|. On the z axis of path 1 (cost_landscape_paper.png), "
        f"{land['near_minimum_5pct_paper']:.0%} of the (k_p, k_v) grid lies within 5% of the "
        f"slice's minimum, spanning k_p from {sp['kp'][0]:.3g} to {sp['kp'][1]:.3g} "
        f"(x{sp['kp_ratio']:.0f}) and k_v from {sp['kv'][0]:.3g} to {sp['kv'][1]:.3g}; only "
        "underdamped corners (large k_p, small k_v) cost more. The axes that a path does not "
        "excite do not enter the cost at all, so their tuned gains are random draws within "
        "the bounds. That is why tuned gains differ between runs and from the paper's, and "
        "why 'NCT gains smaller than CTC's' is a property of a particular search, not of the "
        "cost. The composite cost (`--cost composite`: Eq. 39 plus weighted RMS position "
        f"error and control effort) has {land['near_minimum_5pct_composite']:.0%} of the grid "
        f"within 5% of its minimum, spanning k_p x{spc['kp_ratio']:.0f} and k_v "
        f"x{spc['kv_ratio']:.0f} (cost_landscape_composite.png): "
        + (
            "a sharper valley."
            if land["near_minimum_5pct_composite"] < land["near_minimum_5pct_paper"]
            else "not sharper on this slice (tuning.composite_cost documents its weights)."
        )
        + "\n"
        "- **NCT's gains.** For errors below delta1 the NCT's proportional gain is "
        "k_p delta1^(alpha1 - 1), larger than k_p since alpha1 < 1; comparing raw coefficients "
        "(as the paper does) understates NCT's stiffness. Small-error k_p of NCT over CTC's "
        "k_p: " + ", ".join(f"{row[0]} {row[3]:.2f}" for row in ratio_rows) + ".\n"
        "- **The pilot.** The paper gives no pilot parameters; ours are docs/mechanism.md's "
        f"(T = {pil['delay_s']:g} s, t_lag = {pil['lag_s']:g} s, human-operator values). With "
        "them the error loop e'' + H_e (k_v e' + k_p e) = 0 is unstable for gains of the "
        "paper's scale (the lag alone needs k_v > t_lag k_p); the paper's Table III path-1 "
        f"CTC gains have a z delay margin of {_zdm(s, 'paper_path1_ctc') * 1e3:.0f} ms (negative: "
        "unstable). Only gains of order 1-10 survive, and they cannot catch up the initial "
        "velocity error quickly, so the pilot-aware runs track with errors of centimetres, "
        "not millimetres. 'Compensating the pilot' therefore needs retuning (done here), "
        "and costs accuracy.\n"
        "- **The 5 kg platform.** Neither controller has integral action, so a plant heavier "
        "than the model sags by about (m_plant - m_model) (g + z''_d) / (Mbar_zz k_p3): the "
        "sag depends on the z-axis k_p alone, which Eq. 39 barely constrains, so whether NCT "
        "or CTC sags less is decided by the search. Robust tuning (worst cost over "
        f"{', '.join(f'{m:g}' for m in ROBUST_MASSES)} kg) uses the composite cost by "
        "default, not Eq. 39: Eq. 39 integrates |e''|, an acceleration error, and a steady "
        "sag costs it nothing once settled (a full run had the 5 kg plant at 0.316 m/s, "
        "below the nominal 0.341, so the worst cost was the nominal plant's); the "
        "composite cost's position term grows with the sag. " + _robust_outcome(s) + "\n"
        "- **Rotations on paths 1 and 2.** With the model equal to the plant, computed torque "
        "decouples the axes exactly, so a pure heave (path 1) or a horizontal circle (path 2) "
        "leaves the angles at round-off; the paper's 0.1 and 0.06 deg presumably come from "
        "its prototype and solver, which we cannot reproduce.\n"
        "- **Fig. 9** compares NCT with a neuro-fuzzy adaptive controller of the paper's "
        "ref. 26, whose details are unknown; fig9_payload.png sets our neuro-fuzzy law "
        "(docs/adaptive.md) beside NCT and the adaptive CTC, and fig9_path1_error.png NCT "
        "beside CTC with the tuned gains.\n"
        "- **Path 1 is mostly heave.** Only z is excited on paths 1 and the step; x, y and "
        "the angles stay at round-off, so their gains are not determined by the cost.\n"
    )
    return L


def _robust_outcome(s: dict) -> str:
    """Whether robust tuning reduced the 5 kg sag in this run (computed)."""
    (_, late_n), (_, late_r) = (
        tracks(s["mass_robustness"]["nct_5kg"]),
        tracks(s["mass_robustness"]["robust_5kg"]),
    )
    cost = s["tuning"]["robust_nct"].get("cost_kind", "composite")
    if not (math.isfinite(late_n) and math.isfinite(late_r)):
        return f"In this run (cost {cost}) a 5 kg run failed; see Fig. 10."
    verdict = "reduced" if late_r < late_n else "did not reduce"
    return (
        f"In this run (cost {cost}) robust tuning {verdict} the 5 kg late error: "
        f"{late_r:.2g} m against the path-1 NCT's {late_n:.2g} m."
    )


def _tables_and_runs(s: dict) -> list[str]:
    """Tables III-IV and the tracking of every run."""
    L: list[str] = []
    r, rob, pil = s["runs"], s["mass_robustness"], s["pilot"]
    L.append("## Tables III and IV: tuned gains\n")
    L.append(table_markdown(s["tables"]["ctc"], "ctc"))
    L.append(table_markdown(s["tables"]["nct"], "nct"))
    L.append(
        "Gene order: docs/mechanism.md (k_v1, k_p1, ..., k_v6, k_p6[, alpha1, alpha2, delta1, "
        "delta2]); axes 1-6 = x, y, z, theta, phi, psi. Files: tableIII_ctc.csv, "
        "tableIV_nct.csv, gains/*.json.\n"
    )
    L.append("## Tracking, per run\n")
    L.append(
        "| run | status | cost F (m/s) | max position error (m) | max rotation error "
        "(deg) | after the first period (m) |"
    )
    L.append("| --- | --- | ---: | ---: | ---: | ---: |")
    for key, rec in (
        list(r.items())
        + [(f"paper gains {k}", v) for k, v in s["paper_gains_on_our_mechanism"].items()]
        + [(f"{k} (Fig. 10)", v) for k, v in rob.items()]
        + [(f"step {k}", v) for k, v in s["step"].items()]
        + [(f"pilot {k}", v) for k, v in pil["runs"].items()]
    ):
        e, e2 = rec["max_error_all"], rec["max_error_after_first_period"]
        L.append(
            f"| {key} | {_status(rec)} | {_fmt(rec['cost'], '.4g')} | "
            f"{_fmt(e['position_m'])} | {_fmt(e['rotation_deg'])} | "
            f"{_fmt(e2['position_m'])} |"
        )
    L.append("")
    return L


def _pilot_section(s: dict) -> list[str]:
    """The pilot and the delay margins of every controller."""
    L: list[str] = []
    pil, dm = s["pilot"], s["delay_margins"]
    L.append("## The pilot and the delay margins\n")
    L.append(
        f"Pilot block (Eq. 44): H_e(s) = exp(-T s) / (t_lag s + 1) with T = "
        f"{pil['delay_s']:g} s and t_lag = {pil['lag_s']:g} s (docs/mechanism.md's defaults; "
        "the delay line holds e(0) before t = 0; the lag is discretised exactly at the "
        "step). Delay margin = the extra delay on top of T that each axis' linearised loop "
        "tolerates (hp.delay_margin; NCT at its small-error gains); negative means "
        "unstable with this pilot.\n"
    )
    L.append("| gains | " + " | ".join(f"{a} (ms)" for a in AXES) + " |")
    L.append("| --- | " + " | ".join("---:" for _ in range(6)) + " |")
    for k, d in dm.items():
        L.append(f"| {k} | " + " | ".join(f"{x * 1e3:.0f}" for x in d["delay_margin_s"]) + " |")
    L.append(
        "\nOn path 1 only the z axis is excited, so only its margin matters for Fig. 12; "
        "the other axes' gains are not determined by the cost (see above).\n"
    )
    return L


def _beyond(s: dict, st: Settings) -> list[str]:
    """Beyond the paper, the tuning runs, the files and the settings."""
    L: list[str] = []
    rb5 = s["mass_robustness"]["robust_5kg"]
    L.append("## Beyond the paper\n")
    L.append(
        "- **Robust tuning**: NCT tuned on the worst "
        f"{s['tuning']['robust_nct'].get('cost_kind', 'composite')} cost over plants with "
        f"platform masses {', '.join(f'{m:g}' for m in ROBUST_MASSES)} kg (model 1.5 kg): cost "
        f"{s['tuning']['robust_nct']['cost']:.4g}; on the 5 kg plant: {_status(rb5)}, max z "
        f"error {rb5['max_error']['z_m']:.2g} m (Fig. 10, 'robust NCT').\n"
        "- **CMA-ES against the GA** on path 1 (NCT), same bounds and cost, best cost "
        "within a number of evaluations:\n"
    )
    L.append(format_comparison(s["optimizer_comparison"]["rows"]))
    L.append("## Tuning runs\n")
    L.append("| run | best cost | evaluations | wall time (s) |")
    L.append("| --- | ---: | ---: | ---: |")
    for k, v in s["tuning"].items():
        L.append(
            f"| {k} | {_fmt(v['cost'], '.5g')} | {v['evaluations']} | "
            f"{_fmt(v['wall_time_s'], '.1f')}{' (reused)' if v['reused'] else ''} |"
        )
    L.append("")
    L.append("## Files\n")
    L.append(
        "- `figures/`: fig3_work_energy, fig4_twist_snapshots (+ fig4_twist_animation.gif), "
        "fig6-8 pose vs desired pose (translations in m, rotations in deg), fig9 path-1 "
        "error, fig10 mass robustness, fig11 step, fig12 pilot, cost_landscape_paper and "
        "_composite, convergence_*, error_*, fig9_payload (neuro-fuzzy, NCT, adaptive CTC), "
        "payload_sweep, mass_estimate.\n"
        "- `payload.md`: the payload sweep's first failing masses and verdicts.\n"
        "- `tableIII_ctc.*`, `tableIV_nct.*`, `gains/*.json`, `series/*.csv|npz` (time "
        "series, angles in degrees in the CSV, SI in the npz), `work_energy.csv`, "
        "`cost_landscape.npz`, `summary.json` (every number here), `tuning/*/` (the GA "
        "runs: best.json, logbook.csv, checkpoint.json), `manifest.json`.\n"
        "- Every file records the hexapilot version, the seed and the settings (JSON "
        "`meta`, CSV `#` lines, PNG text chunks, this file's first line).\n"
    )
    L.append("## Settings\n")
    L.append("```json\n" + json.dumps(jsonable(st.as_dict()), indent=2) + "\n```\n")
    return L


def _ratio_rows(s: dict) -> list[tuple]:
    """(path, kp, kv, small-error kp, effort) ratios NCT/CTC (raw coefficients, as the paper
    compares them)."""
    ours = s["gain_ratios"]["ours"]
    return [
        (p, ours[p]["kp"], ours[p]["kv"], ours[p]["small_error_kp"], ours[p]["effort"])
        for p in PATHS
    ]


def report_markdown(s: dict, st: Settings, meta: dict) -> str:
    """REPORT.md: the paper's claims beside our measurements, from the summary only.

    Parameters
    ----------
    s : dict
        From :func:`hexapilot.studies.reproduce.compute.summarize`.
    st : Settings
        The settings.
    meta : dict
        The run's metadata.
    """
    claims = [
        "## The paper's claims beside ours\n",
        "| claim (paper) | paper | ours, measured | criterion | agrees? | where |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for part in (
        _path_claims,
        _gain_claim,
        _robust_claim,
        _payload_claims,
        _pilot_claim,
        _energy_claim,
    ):
        claims += part(s)
    sections = (
        _differences(s)
        + _payload_section(s)
        + _tables_and_runs(s)
        + _pilot_section(s)
        + _beyond(s, st)
    )
    return "\n".join(_intro(s, st, meta) + claims + sections)
