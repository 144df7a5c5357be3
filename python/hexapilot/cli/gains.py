"""--genes and --gains-file: where the gains of a run come from (the scenario's, a list of genes,
the paper's Tables III/IV, or a best.json)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hexapilot.cli.options import CliError
from hexapilot.genes import CONTROLLERS, gene_names
from hexapilot.io import read_json
from hexapilot.paper import PATHS, paper_genes
from hexapilot.scenario import Scenario, parse_genes
from hexapilot.studies.runs import genes_from_best, paper_table

__all__ = ["format_genes", "load_gains_file", "resolve_genes"]


def format_genes(genes) -> str:
    """Genes as a comma-separated list (6 significant digits), as ``--genes`` takes them.

    Parameters
    ----------
    genes : array_like (G,)
        The genes.
    """
    return ",".join(f"{x:.6g}" for x in np.asarray(genes, float))


def load_gains_file(path: str | Path, controller: str | None) -> tuple[str, np.ndarray]:
    """(controller, genes) from a best.json / gains JSON: {"controller": ..., "genes": [...]}.

    Parameters
    ----------
    path : path
        The JSON file: ``genes`` a list, or a map of every gene name to its value (tune's
        best.json); ``controller`` optional (else from the number of genes).
    controller : {"ctc", "nct"}, optional
        The controller asked for on the command line (must match the file's).

    Raises
    ------
    CliError
        An unreadable file, invalid JSON, no genes, a map missing genes (named), a
        controller mismatch.
    """
    path = Path(path)
    try:
        d = read_json(path)
    except OSError as exc:
        raise CliError(f"--gains-file: cannot read {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise CliError(f"--gains-file: {path} is not valid JSON: {exc}") from None
    try:
        genes = genes_from_best(d, str(path)) if isinstance(d, dict) else None
    except ValueError as exc:
        raise CliError(f"--gains-file: {exc}") from None
    if genes is None:
        raise CliError(f"--gains-file: {path} has no 'genes' (a list, or a map of gene names)")
    kind = d.get("controller")
    if kind is None:
        by_length = [k for k in CONTROLLERS if len(gene_names(k)) == len(genes)]
        kind = by_length[0] if len(by_length) == 1 else None  # 18 genes: two controllers
    if controller is not None and kind is not None and controller != kind:
        raise CliError(f"--gains-file: {path} holds {kind} gains, but --controller is {controller}")
    kind = kind or controller
    if kind not in CONTROLLERS:
        raise CliError(f"--gains-file: {path}: unknown controller {kind!r}")
    return kind, parse_genes(genes, kind, field="genes", source=str(path))


def resolve_genes(
    sc: Scenario, controller: str | None, genes: str | None, gains_file: str | None
) -> tuple[str, np.ndarray, str]:
    """The controller and genes of a run, and where they came from.

    Parameters
    ----------
    sc : Scenario
        The scenario (its controller and genes are the default).
    controller : {"ctc", "nct"}, optional
        The controller asked for.
    genes : str, optional
        A comma-separated list, or ``paper`` (the paper's Table III/IV gains of the
        scenario's path; for other scenarios, those of path 1).
    gains_file : str, optional
        A best.json or gains JSON (:func:`load_gains_file`).

    Returns
    -------
    (str, ndarray (G,), str)
        Controller, genes, and where they came from (for the records).
    """
    if genes is not None and gains_file is not None:
        raise CliError("give either --genes or --gains-file, not both")
    if gains_file is not None:
        kind, g = load_gains_file(gains_file, controller)
        return kind, g, f"gains file {gains_file}"
    kind = controller or sc.controller
    if genes is not None:
        if genes.strip().lower() == "paper":
            path = sc.trajectory if sc.trajectory in PATHS else "path1"
            return (
                kind,
                np.array(paper_genes(kind, path)),
                f"the paper's {paper_table(kind)}, {path}",
            )
        return kind, parse_genes(genes, kind, field="--genes"), "--genes"
    if sc.genes is not None and kind == sc.controller:
        return kind, sc.genes, f"scenario {sc.source} (controller.genes)"
    raise CliError(
        "no gains: give --genes (comma-separated, or 'paper' for the paper's "
        "Tables III/IV) or --gains-file best.json"
    )
