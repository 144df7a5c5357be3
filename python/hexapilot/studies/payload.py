"""Unknown payloads: the paper's Fig. 9 on our mechanism and the payload sweep (docs/adaptive.md).

Compute, then render: :func:`compare_payloads` runs everything and returns a
:class:`PayloadComparison` of numbers (with the verdicts on the paper's claims computed from
them); :func:`payload_figures` draws it; :func:`payload_table` writes the failure-mass table.

- Fig. 9: path 1 position error of the neuro-fuzzy controller beside NCT and the adaptive CTC,
  plant = model (the paper's gains: Table III for the CTC-based laws, Table IV for NCT).
- Sweep: the 1.5 kg model on plants of platform mass ``masses``: the platform plus a payload
  (:func:`payload_plant`) whose COM is at the body origin or at ``com_offset``, on
  path 1 and the step, for CTC, NCT, integral CTC, adaptive CTC and neuro-fuzzy. The late error
  is the largest position error ``|e_xyz|`` over the run's last quarter; a controller *tracks*
  if its run ends ok with a late error below ``criterion`` (1 cm).
- Verdicts on the paper's claims (Sec. 5.1): "the neuro-fuzzy controller could not track the
  desired trajectory with a mass discrepancy higher than 3 kg" and "NCT tracks path 1 with a
  5 kg platform", each computed by :func:`claim_verdicts` from the sweep's numbers.
- Identifiability: which payload parameters a path excites (persistent excitation), from the
  regressor Y along the desired motion (:func:`excitation`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hexapilot import _core
from hexapilot.adaptive import AdaptiveCTC, IntegralCTC, NeuroFuzzy, payload_parameters
from hexapilot.controllers import CTC, NCT
from hexapilot.paper import TABLE_III_CTC as PAPER_CTC
from hexapilot.paper import TABLE_IV_NCT as PAPER_NCT
from hexapilot.simulation import map_threads, simulate, trajectory

__all__ = [
    "CONTROLLERS",
    "PayloadComparison",
    "Verdict",
    "claim_verdicts",
    "compare_payloads",
    "excitation",
    "payload_figures",
    "payload_plant",
    "payload_table",
]

CONTROLLERS = ("ctc", "nct", "integral_ctc", "adaptive_ctc", "neuro_fuzzy")
LABELS = {
    "ctc": "CTC",
    "nct": "NCT",
    "integral_ctc": "integral CTC",
    "adaptive_ctc": "adaptive CTC",
    "neuro_fuzzy": "neuro-fuzzy",
}
CRITERION = 0.01  # [m]: "tracks" means a late position error below 1 cm
# Plant platform masses of the sweep [kg].
MASSES = (1.5, 2.0, 3.0, 4.0, 4.5, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
# The offset case's payload COM: 3 cm forward and 5 cm above the joint plane [m].
COM_OFFSET = (0.03, 0.0, 0.05)
PATHS = ("path1", "step")
CLAIM_DISCREPANCY = 3.0  # [kg]: the paper's neuro-fuzzy limit
CLAIM_NCT_MASS = 5.0  # [kg]: the paper's Fig. 10 plant


def payload_plant(model, mass: float, com: Sequence[float] = (0.0, 0.0, 0.0)):
    """The model's platform carrying a payload, with total platform mass ``mass`` [kg].

    The payload, of mass ``mass - model mass``, has its COM at ``com`` (body frame) [m] and
    the inertia about its COM of the model's platform scaled by its mass (the same disc). The
    two bodies' 10 inertial parameters add (about the body origin, see
    :func:`hexapilot.adaptive.payload_parameters`), so the plant's COM is the mass-weighted
    mean and its inertia follows by the parallel-axis theorem.

    Parameters
    ----------
    model : Platform
        The controllers' model (the platform without payload).
    mass : float
        The plant's total platform mass [kg], at least the model's.
    com : array_like (3,)
        The payload's centre of mass in the platform's body frame [m].
    """
    m0 = float(model.platform_mass)
    mp = float(mass) - m0
    if mp < 0:
        raise ValueError(
            f"mass = {mass} kg is below the model's platform_mass = {m0} kg (a payload adds mass)"
        )
    c = np.asarray(com, dtype=float)
    I0 = np.asarray(model.platform_inertia, dtype=float)
    payload_theta_I = I0 * (mp / m0) + mp * (c @ c * np.eye(3) - np.outer(c, c))
    th = payload_parameters(model)
    m = th[0] + mp
    mc = th[1:4] + mp * c
    I_o = (
        np.array([[th[4], th[5], th[6]], [th[5], th[7], th[8]], [th[6], th[8], th[9]]])
        + payload_theta_I
    )
    cc = mc / m
    p = model.copy()
    p.platform_mass = m
    p.platform_com = cc
    p.platform_inertia = I_o - m * (cc @ cc * np.eye(3) - np.outer(cc, cc))
    return p


def _controller(name: str, model):
    """The paper-scale controllers: Table III path-1 gains (critically damped, so the adaptive
    law's Lambda = kv / 2) for the CTC-based laws, Table IV path-1 genes for NCT."""
    g = np.asarray(PAPER_CTC["path1"])
    kv, kp = g[0::2], g[1::2]
    if name == "ctc":
        return CTC(model, kv, kp)
    if name == "nct":
        return NCT.from_genes(model, PAPER_NCT["path1"])
    if name == "integral_ctc":
        return IntegralCTC(model, kv, kp)
    if name == "adaptive_ctc":
        return AdaptiveCTC(model, kv, kp)
    if name == "neuro_fuzzy":
        return NeuroFuzzy(model, kv, kp, lambda_=kv / 2)
    raise ValueError(f"unknown controller {name!r}: expected one of {CONTROLLERS}")


def late_error(res) -> float:
    """Largest position error |e_xyz| over the run's last quarter [m]; inf if the run failed."""
    if not res.ok:
        return float("inf")
    late = res.t >= 0.75 * res.t_span - 1e-12
    return float(np.linalg.norm(res.e[late, :3], axis=1).max())


@dataclass
class Verdict:
    """One claim of the paper, the criterion it was judged by, and the outcome.

    Parameters
    ----------
    claim : str
        The paper's claim.
    criterion : str
        What "holds" means, with its threshold.
    holds : bool
        Whether this run's numbers meet the criterion (computed, not typed).
    evidence : str
        The numbers the verdict rests on.
    """

    claim: str
    criterion: str
    holds: bool
    evidence: str

    @property
    def answer(self) -> str:
        return "yes" if self.holds else "no"


def _first_failure(masses: np.ndarray, errors: np.ndarray, criterion: float) -> float:
    bad = ~(errors < criterion)  # inf (failed run) and nan count as failures
    return float(masses[np.argmax(bad)]) if bad.any() else float("nan")


def claim_verdicts(
    masses: Sequence[float],
    late: Mapping[str, Sequence[float]],
    model_mass: float,
    criterion: float = CRITERION,
) -> list:
    """The paper's payload claims judged on path 1 with the COM at the origin.

    Parameters
    ----------
    masses : array_like (M,)
        Plant platform masses [kg], increasing.
    late : mapping of controller name -> array_like (M,)
        Late position error per mass [m] (inf for a failed run); needs "nct" and "neuro_fuzzy".
    model_mass : float
        The controllers' model's platform mass [kg].
    criterion : float
        A controller tracks at a mass if its late error is below this [m].

    Returns
    -------
    list of Verdict
        (1) neuro-fuzzy fails at every swept mass with a discrepancy above 3 kg and tracks at
        every one up to 3 kg; (2) NCT tracks at 5 kg; (3) NCT tracks up to a larger mass than
        the neuro-fuzzy controller.
    """
    m = np.asarray(masses, dtype=float)
    nf, nct = np.asarray(late["neuro_fuzzy"], float), np.asarray(late["nct"], float)
    crit = f"late position error (last quarter of the run) < {criterion * 100:g} cm"
    over = m - model_mass > CLAIM_DISCREPANCY + 1e-12
    fails_over = bool(np.all(~(nf[over] < criterion))) if over.any() else False
    tracks_under = bool(np.all(nf[~over] < criterion))
    worst_under = np.max(nf[~over]) if (~over).any() else float("nan")
    best_over = np.min(nf[over]) if over.any() else float("nan")
    v1 = Verdict(
        claim=f"the neuro-fuzzy controller cannot track with a mass discrepancy above {CLAIM_DISCREPANCY:g} kg",
        criterion=crit,
        holds=fails_over and tracks_under,
        evidence=(
            f"neuro-fuzzy late error up to {worst_under:.3g} m at discrepancies <= {CLAIM_DISCREPANCY:g} kg, "
            f"at least {best_over:.3g} m above"
        ),
    )
    i5 = np.flatnonzero(np.isclose(m, CLAIM_NCT_MASS))
    e5 = float(nct[i5[0]]) if i5.size else float("nan")
    v2 = Verdict(
        claim=f"NCT tracks path 1 with a {CLAIM_NCT_MASS:g} kg platform",
        criterion=crit,
        holds=bool(e5 < criterion),
        evidence=f"NCT late error {e5:.3g} m at {CLAIM_NCT_MASS:g} kg"
        if i5.size
        else "5 kg not in the sweep",
    )
    f_nct, f_nf = _first_failure(m, nct, criterion), _first_failure(m, nf, criterion)

    def rank(f):
        return np.inf if np.isnan(f) else f

    v3 = Verdict(
        claim="NCT is more robust to the platform mass than the neuro-fuzzy controller",
        criterion=f"NCT first fails ({crit} violated) at a larger mass than the neuro-fuzzy controller",
        holds=bool(rank(f_nct) > rank(f_nf)),
        evidence=f"first failing mass: NCT {_mass_text(f_nct, m)}, neuro-fuzzy {_mass_text(f_nf, m)}",
    )
    return [v1, v2, v3]


def _mass_text(f: float, masses) -> str:
    return f"none up to {np.max(masses):g} kg" if np.isnan(f) else f"{f:g} kg"


def excitation(model, path: str, threshold: float = 1e-9) -> dict:
    """Which payload parameters a path can identify (persistent excitation).

    Along the desired motion (u_d, u_d_dot, u_d_ddot) of ``path`` at the dt = 1 ms samples,
    the regressor columns Y_i(t) tell how strongly each parameter enters the dynamics: theta_i
    is identifiable only if its column is not identically zero and is not a combination of the
    others (the Gram matrix W = sum Y^T Y restricted to the excited columns has full rank).

    Returns
    -------
    dict
        ``rms`` (10,): RMS of each column's norm [the column's units]; ``excited`` and
        ``unexcited``: parameter names; ``rank``: rank of W; ``combined``: whether the excited
        columns are independent (rank equal to their number).

    Parameters
    ----------
    model : Platform
        The mechanism whose regressor is evaluated.
    path : str
        A built-in trajectory name (``hp.trajectory``).
    threshold : float
        A column counts as excited when its RMS exceeds this fraction of the largest.
    """
    traj = trajectory(path)
    t = np.arange(0.0, traj.default_t_span + 5e-4, 1e-3)
    u, ud, udd = traj.evaluate(t)
    Ys = np.array([_core.payload_regressor(model, u[k], ud[k], udd[k]) for k in range(t.size)])
    rms = np.sqrt(np.mean(np.sum(Ys**2, axis=1), axis=0))
    names = list(_core.payload_parameter_names())
    on = rms > threshold * rms.max()
    W = np.einsum("kij,kil->jl", Ys, Ys)
    s = np.sqrt(np.diag(W))
    Wn = W[np.ix_(on, on)] / np.outer(s[on], s[on])  # scaled: the rank does not depend on units
    rank = int(np.linalg.matrix_rank(Wn, tol=1e-9))
    return {
        "rms": rms,
        "excited": [n for n, o in zip(names, on) if o],
        "unexcited": [n for n, o in zip(names, on) if not o],
        "rank": rank,
        "combined": rank == int(on.sum()),
    }


@dataclass
class PayloadComparison:
    """Numbers of the comparison (see the module docstring).

    Attributes
    ----------
    masses : ndarray (M,)
        Plant platform masses [kg]; the model's is ``model_mass``.
    model_mass : float
        The controllers' model's platform mass [kg].
    paths : tuple of str
        The paths swept (path 1 and the step).
    controllers : tuple of str
        The controllers compared (CTC, NCT, integral CTC, adaptive CTC, neuro-fuzzy).
    com_offset : ndarray (3,)
        The offset case's payload COM [m] (the other case has it at the body origin).
    late_error : dict
        ``(path, case, controller) -> ndarray (M,)`` late position error [m] (inf: run failed);
        case is "centred" or "offset".
    status : dict
        The same keys -> list of run statuses.
    first_failure : dict
        The same keys -> the first swept mass where the controller does not track [kg]
        (nan: tracks at every swept mass).
    fig9 : dict
        controller -> (t (n,), e (n, 3)): path 1 position error with plant = model [s, m].
    mass_estimate : dict
        path -> (t (n,), m_hat (n,)): the adaptive CTC's mass estimate on the
        ``estimate_mass`` plant (COM centred) [s, kg].
    estimate_mass : float
        That plant's mass [kg].
    excitation : dict
        path -> :func:`excitation`'s dict.
    verdicts : list of Verdict
        :func:`claim_verdicts` on path 1, COM centred.
    criterion : float
        [m].
    """

    masses: np.ndarray
    model_mass: float
    com_offset: np.ndarray
    paths: tuple
    controllers: tuple
    late_error: dict
    status: dict
    first_failure: dict
    fig9: dict
    mass_estimate: dict
    estimate_mass: float
    excitation: dict
    verdicts: list = field(default_factory=list)
    criterion: float = CRITERION


def compare_payloads(
    model=None,
    masses: Sequence[float] = MASSES,
    com_offset: Sequence[float] = COM_OFFSET,
    paths: Sequence[str] = PATHS,
    controllers: Sequence[str] = CONTROLLERS,
    criterion: float = CRITERION,
    estimate_mass: float = 5.0,
    threads: int = 2,
) -> PayloadComparison:
    """Run Fig. 9, the payload sweep and the identifiability analysis.

    Parameters
    ----------
    model : Platform, optional
        The controllers' model (default ``Platform()``, 1.5 kg).
    masses : sequence of float
        Plant platform masses [kg], increasing.
    com_offset : sequence of 3 float
        The payload's COM in the offset case, body frame [m].
    paths : sequence of str
        Scenarios of the sweep ("path1" is needed for the verdicts).
    controllers : sequence of str
        Names from :data:`CONTROLLERS`.
    criterion : float
        "Tracks" threshold of the late position error [m].
    estimate_mass : float
        Plant mass of the mass-estimate series [kg].
    threads : int
        Runs in parallel (the core releases the GIL).

    Returns
    -------
    PayloadComparison
    """
    model = _core.Platform() if model is None else model
    masses = np.asarray(masses, dtype=float)
    cases = {"centred": np.zeros(3), "offset": np.asarray(com_offset, dtype=float)}
    jobs = [
        (p, c, n, i) for p in paths for c in cases for n in controllers for i in range(masses.size)
    ]
    ctrls = {n: _controller(n, model) for n in controllers}
    trajs = {p: trajectory(p) for p in paths}

    def run(job):
        p, c, n, i = job
        res = simulate(payload_plant(model, masses[i], cases[c]), ctrls[n], trajs[p])
        return late_error(res), res.status

    outcomes = map_threads(run, jobs, max(1, int(threads)))
    late, status = {}, {}
    for (p, c, n, i), (err, st) in zip(jobs, outcomes):
        late.setdefault((p, c, n), np.full(masses.size, np.nan))[i] = err
        status.setdefault((p, c, n), [""] * masses.size)[i] = st
    first = {k: _first_failure(masses, v, criterion) for k, v in late.items()}

    fig9 = {}
    for n in ("neuro_fuzzy", "nct", "adaptive_ctc"):
        if n in ctrls:
            res = simulate(model, ctrls[n], trajs.get("path1") or trajectory("path1"))
            fig9[n] = (res.t, res.e[:, :3])
    estimates = {}
    if "adaptive_ctc" in ctrls:
        for p in paths:
            res = simulate(payload_plant(model, estimate_mass), ctrls["adaptive_ctc"], trajs[p])
            estimates[p] = (res.t, res.estimates[:, 0])
    verdicts = []
    if "path1" in paths and {"nct", "neuro_fuzzy"} <= set(controllers):
        verdicts = claim_verdicts(
            masses,
            {n: late[("path1", "centred", n)] for n in controllers},
            model.platform_mass,
            criterion,
        )
    return PayloadComparison(
        masses=masses,
        model_mass=float(model.platform_mass),
        com_offset=cases["offset"],
        paths=tuple(paths),
        controllers=tuple(controllers),
        late_error=late,
        status=status,
        first_failure=first,
        fig9=fig9,
        mass_estimate=estimates,
        estimate_mass=float(estimate_mass),
        excitation={p: excitation(model, p) for p in paths},
        verdicts=verdicts,
        criterion=criterion,
    )


def payload_table(s: PayloadComparison) -> str:
    """Markdown: per path and COM case, the first plant mass where each controller does not
    track (late error >= criterion or a failed run), then the verdicts.

    Parameters
    ----------
    s : PayloadComparison
        The comparison (:func:`compare_payloads`).
    """
    lines = [
        (
            f"Model {s.model_mass:g} kg; a controller fails at a mass when its late position error "
            f"(last quarter of the run) reaches {s.criterion * 100:g} cm or the run fails "
            f"(workspace, divergence). Masses swept: {', '.join(f'{m:g}' for m in s.masses)} kg."
        ),
        "",
        "| path | COM | " + " | ".join(LABELS[n] for n in s.controllers) + " |",
        "|---|---|" + "---|" * len(s.controllers),
    ]
    for p in s.paths:
        for c in ("centred", "offset"):
            com = (
                "origin"
                if c == "centred"
                else "(" + ", ".join(f"{x * 100:g}" for x in s.com_offset) + ") cm"
            )
            cells = []
            for n in s.controllers:
                f = s.first_failure[(p, c, n)]
                if np.isnan(f):
                    cells.append(f"none up to {s.masses.max():g} kg")
                else:
                    i = int(np.flatnonzero(s.masses == f)[0])
                    st = s.status[(p, c, n)][i]
                    cells.append(f"{f:g} kg" + ("" if st == "ok" else f" ({st})"))
            lines.append(f"| {p} | {com} | " + " | ".join(cells) + " |")
    lines += ["", "| claim | criterion | holds | evidence |", "|---|---|---|---|"]
    lines += [f"| {v.claim} | {v.criterion} | {v.answer} | {v.evidence} |" for v in s.verdicts]
    return "\n".join(lines)


def payload_figures(s: PayloadComparison, directory, meta=None) -> list:
    """Draw Fig. 9, the sweep and the mass estimate as PNGs in ``directory``; returns the paths.

    The only function of this module that imports matplotlib (through hexapilot.plots).

    Parameters
    ----------
    s : PayloadComparison
        The comparison (:func:`compare_payloads`).
    directory : path
        Where the PNGs go (created if missing).
    meta : mapping, optional
        A run's metadata, stored in each PNG (:func:`hexapilot.plots.save_figure`).
    """
    from hexapilot import plots

    plt = plots.plt
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for n, (t, e) in s.fig9.items():
        for i, ax in enumerate(axes):
            ax.plot(t, e[:, i] * 1e3, label=LABELS[n])
    for i, ax in enumerate(axes):
        plots._min_span(ax, 0.1)  # round-off-sized errors (x, y on path 1) drawn as flat
        ax.set_ylabel(f"e_{'xyz'[i]} [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend()
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Fig. 9 on our mechanism: path 1 position error, plant = model")
    paths.append(plots.save_figure(fig, out / "fig9_payload.png", meta))

    cases = ("centred", "offset")
    fig, axes = plt.subplots(
        len(s.paths), 2, figsize=(10, 3.6 * len(s.paths)), squeeze=False, sharex=True
    )
    for r, p in enumerate(s.paths):
        for c, case in enumerate(cases):
            ax = axes[r][c]
            for n in s.controllers:
                e = np.asarray(s.late_error[(p, case, n)], float)
                ok = np.isfinite(e)
                (line,) = ax.semilogy(s.masses[ok], e[ok], "o-", label=LABELS[n], ms=3)
                if (~ok).any():
                    ax.plot(
                        s.masses[~ok],
                        np.full((~ok).sum(), 0.5),
                        "x",
                        color=line.get_color(),
                    )
            ax.axhline(s.criterion, color="k", lw=0.8, ls="--")
            com = (
                "COM at origin"
                if case == "centred"
                else f"COM offset {np.round(s.com_offset * 100, 1).tolist()} cm"
            )
            ax.set_title(f"{p}, {com}", fontsize=9)
            ax.grid(alpha=0.3, which="both")
            ax.set_ylabel("late position error [m]")
    for ax in axes[-1]:
        ax.set_xlabel("plant platform mass [kg] (model 1.5 kg)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"Payload sweep (x at 0.5 m: run failed; dashed: {s.criterion * 100:g} cm)")
    paths.append(plots.save_figure(fig, out / "payload_sweep.png", meta))

    if s.mass_estimate:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for p, (t, m) in s.mass_estimate.items():
            ax.plot(t, m, label=p)
        ax.axhline(s.estimate_mass, color="k", lw=0.8, ls="--", label="plant")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("mass estimate [kg]")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.suptitle(f"Adaptive CTC: mass estimate, {s.estimate_mass:g} kg plant, 1.5 kg model")
        paths.append(plots.save_figure(fig, out / "mass_estimate.png", meta))
    return paths
