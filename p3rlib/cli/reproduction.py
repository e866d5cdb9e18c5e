"""The whole reproduction in one call: fit, simulate, figures, CSVs and the scorecard."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from ..files import OutputError, OutputFiles
from ..p3r.io import write_csv
from ..p3r.scenario import load_scenario
from ..p3r.simulation import simulate
from ..studies.convergence import dt_study
from ..studies.fit import fit_reconstruction
from ..studies.paper_comparison import (
    continuity_table,
    reconstruction_choices,
    scorecard,
    scorecard_markdown,
)
from ..viz.plots import figure3_positions, figure4_velocities, figure5_accelerations, figure6_pr

__all__ = ["reproduce", "FIGURES", "FILES"]

#: File name -> figure function.
FIGURES = {
    "fig3_positions.png": figure3_positions,
    "fig4_velocities.png": figure4_velocities,
    "fig5_accelerations.png": figure5_accelerations,
    "fig6_pr.png": figure6_pr,
}

#: Every file :func:`reproduce` writes, in the order it writes them.
FILES = ("scenario.json", "abrupt.csv", "smooth.csv", "scorecard.json", "scorecard.md",
         *FIGURES)


def _clean(x):
    """JSON-safe copy: NaN and inf become None."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def reproduce(out, scenario=None, fit: bool = True, progress: bool = True) -> dict:
    """Run the reproduction and write its files into the folder ``out``.

    Writes ``scenario.json`` (the fitted scenario, readable by
    :func:`p3rlib.p3r.scenario.load_scenario`), ``abrupt.csv``, ``smooth.csv``,
    ``scorecard.json``, ``scorecard.md`` and the four figures (:data:`FILES`).
    All or nothing, by the rules of :mod:`p3rlib.files`: every target is
    checked before the computation starts, and the files replace those in
    ``out`` only once all of them are written; on an error ``out`` is as it was.
    Other files in ``out`` are left alone.

    Raises
    ------
    p3rlib.files.OutputError
        ``out`` is not a folder, or one of the files cannot be written there.

    Returns
    -------
    dict
        A summary: the fitted parameters, the event times and the file names.

    Examples
    --------
    >>> import tempfile
    >>> summary = reproduce(tempfile.mkdtemp(), fit=False, progress=False)
    >>> sorted(summary["files"])[:3]
    ['abrupt.csv', 'fig3_positions.png', 'fig4_velocities.png']
    """
    out = Path(out)
    if os.path.lexists(out) and not out.is_dir():
        raise OutputError(f"--out {out} exists and is not a folder")
    with OutputFiles([out / name for name in FILES]) as staged:
        return _reproduce(out, {name: staged[out / name] for name in FILES}, scenario, fit,
                          progress)


def _reproduce(out, paths, scenario, fit, progress):
    sc = load_scenario(scenario)
    fr = fit_reconstruction(sc, progress=progress) if fit else None
    if fr is not None:
        sc = fr.scenario
    abrupt, smooth = simulate(sc, "abrupt"), simulate(sc, "smooth")
    score = scorecard(abrupt, smooth, fitted=fr is not None)
    choices = reconstruction_choices(sc, fr)
    cont = continuity_table(abrupt, smooth)
    dts = dt_study(sc, progress=progress)
    files = []

    def put(name, text):
        paths[name].write_text(text, encoding="utf-8")
        files.append(name)

    put("scenario.json", json.dumps(sc.to_dict(), indent=2) + "\n")
    for name, res in (("abrupt.csv", abrupt), ("smooth.csv", smooth)):
        with paths[name].open("w", newline="", encoding="utf-8") as f:  # already staged
            write_csv(res, f)
        files.append(name)
    card = {"scorecard": score, "reconstruction": choices, "continuity": cont,
            "dt_study": dts,
            "fit": None if fr is None else {"targets": fr.targets, "achieved": fr.achieved,
                                            "residuals": fr.residuals,
                                            "grid_events": fr.grid_events,
                                            "evaluations": fr.evaluations}}
    put("scorecard.json", json.dumps(_clean(card), indent=2) + "\n")
    put("scorecard.md", scorecard_markdown(score, choices, cont, dts, fr))
    for name, fn in FIGURES.items():
        fn(abrupt, smooth).savefig(paths[name], dpi=110)
        files.append(name)
    # JSON-safe: an event the run never reaches is null, never a bare NaN
    return _clean({"q_A0": sc.q_A0, "v_A": sc.v_A, "fitted": fr is not None,
                   "events": {r["quantity"]: r["reproduced"] for r in score[:4]},
                   "abrupt_peak_pr_acceleration": score[4]["reproduced"], "files": files})
