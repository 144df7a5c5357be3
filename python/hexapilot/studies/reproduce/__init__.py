"""``hexapilot reproduce``: the paper's Section 5 end to end, and REPORT.md.

Compute first, render second (one module each): :mod:`~hexapilot.studies.reproduce.compute` runs
and measures everything and reduces it to a summary of numbers;
:mod:`~hexapilot.studies.reproduce.render` writes the files and figures and
:mod:`~hexapilot.studies.reproduce.report` the prose (REPORT.md), both from the computation and its
summary. The steps:

1. Tune CTC and NCT on paths 1-3 with the GA of Table I (tuning.tune; ``--quick``:
   population 20, 5 generations), plus, beyond the paper, pilot-aware tuning on path 1 (the
   default pilot T = 0.2 s, t_lag = 0.1 s), robust NCT tuning over platform masses 1.5, 1.8
   and 5 kg, and CMA-ES on path 1 (NCT) with the GA's budget.
2. Simulate: every tuned controller on its path (Figs. 6-9), path 1 with the plant's platform
   at 1.8 and 5 kg and the model at 1.5 kg (Fig. 10), the step (Fig. 11), path 1 with the
   pilot (Fig. 12), the twist for the work-energy balance (Fig. 3) and its snapshots (Fig. 4),
   and a slice of the cost over (k_p, k_v) of the z axis.
3. Write Tables III-IV (CSV and Markdown, the paper's values beside ours), the figures, the
   numbers (summary.json), and REPORT.md with the paper's claims beside our measurements.

Everything goes into ``.DIR.partial`` and is renamed to DIR at the end (see RunFolder).
An interrupted or failed run leaves ``.DIR.partial``; running the same command again reuses
the tuning runs already finished there (and resumes a GA from its checkpoint).
"""

from __future__ import annotations

from hexapilot.io import RunFolder, make_meta, write_json, write_markdown
from hexapilot.paper import TABLE_I
from hexapilot.studies.reproduce.compute import compute, summarize
from hexapilot.studies.reproduce.render import write_files
from hexapilot.studies.reproduce.report import headline, report_markdown
from hexapilot.studies.reproduce.settings import Log, Settings
from hexapilot.studies.tune import seed_everything

__all__ = ["Settings", "run"]


def run(st: Settings, out, overwrite: bool = False) -> int:
    """The paper's Section 5 end to end: tune, simulate, write the run folder and REPORT.md.

    Parameters
    ----------
    st : Settings
        The settings (checked by the caller).
    out : path
        The run folder.
    overwrite : bool
        Replace an existing run folder (only once the new run is complete).

    Returns
    -------
    int
        The exit code (0).
    """
    log = Log()
    table_i = {
        "selection": f"tournament (size {TABLE_I['tournament_size']})",
        "crossover": f"arithmetic, rate {TABLE_I['crossover_rate']}",
        "mutation": f"uniform, rate {TABLE_I['mutation_rate']} per gene",
        "population": st.population,
        "generations": st.generations,
    }
    meta = make_meta("reproduce", st.seed, st.as_dict(), table_I=table_i)
    seed_everything(st.seed)
    with RunFolder(out, meta, overwrite=overwrite, keep_partial=True) as folder:
        log(f"reproduce ({'quick' if st.quick else 'full Table I'} settings) into {folder.tmp}")
        comp = compute(folder, st, log)
        summary = summarize(comp)
        log("writing tables, series and figures")
        write_files(folder, meta, comp, summary)
        write_json(folder.path("summary.json"), summary, meta)
        write_markdown(folder.path("REPORT.md"), report_markdown(summary, st, meta), meta)
        out = folder.out
        # The partial folder is renamed when the with-block ends.
    log(f"wrote {out} (REPORT.md, {len(list((out / 'figures').glob('*.png')))} figures)")
    print()
    print(headline(summary))
    return 0
