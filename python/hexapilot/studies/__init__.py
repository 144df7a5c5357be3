"""Studies: compute, then a summary of numbers, then files, figures and prose rendered from it.

A study takes settings (never command-line options) and writes a run folder: a scenario's run
(:mod:`~hexapilot.studies.runs`), its tuning (:mod:`~hexapilot.studies.tune`) and a cueing
scenario's (:mod:`~hexapilot.studies.cueing_tune`), the paper's Section 5
(:mod:`~hexapilot.studies.reproduce`), the payload comparison
(:mod:`~hexapilot.studies.payload`) and default against tuned cueing on every manoeuvre
(:mod:`~hexapilot.studies.cue_all`). docs/architecture.md draws the floors.
"""
