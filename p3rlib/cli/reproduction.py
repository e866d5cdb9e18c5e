"""The whole reproduction in one call: fit, simulate, figures, CSVs and the scorecard.

The figures are written in one or more formats (PNG, PDF, SVG), PNG at 200 dots
per inch unless told otherwise (:mod:`p3rlib.cli.options` checks what a caller
asks for).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable

from ..files import OutputFiles, output_folder
from ..p3r.io import write_csv
from ..p3r.scenario import load_scenario
from ..p3r.simulation import ENGINES, default_engine, simulate
from ..studies.convergence import dt_study
from ..studies.falsification import peak_hypotheses
from ..studies.fit import fit_reconstruction
from ..studies.paper_comparison import (
    continuity_table,
    reconstruction_choices,
    scorecard,
    scorecard_markdown,
)
from ..studies.work import reproduce_work
from ..viz.plots import figure3_positions, figure4_velocities, figure5_accelerations, figure6_pr
from .options import DEFAULT_DPI, check_dpi, figure_formats

__all__ = ["reproduce", "FIGURES", "FILES", "output_files"]

#: Figure name (without its extension) -> figure function.
_FIGURE_FUNCTIONS = {
    "fig3_positions": figure3_positions,
    "fig4_velocities": figure4_velocities,
    "fig5_accelerations": figure5_accelerations,
    "fig6_pr": figure6_pr,
}
#: File name -> figure function, in the default format (PNG).
FIGURES = {f"{stem}.png": fn for stem, fn in _FIGURE_FUNCTIONS.items()}

_DATA_FILES = ("scenario.json", "abrupt.csv", "smooth.csv", "scorecard.json", "scorecard.md")
#: Every file :func:`reproduce` writes by default (PNG figures), in the order it writes them.
FILES = (*_DATA_FILES, *FIGURES)


def output_files(formats: Iterable[str] = ("png",)) -> tuple[str, ...]:
    """Every file :func:`reproduce` writes for these figure formats, in writing order.

    Examples
    --------
    >>> output_files(("png", "pdf"))[-3:]
    ('fig5_accelerations.pdf', 'fig6_pr.png', 'fig6_pr.pdf')
    >>> output_files() == FILES
    True
    """
    formats = figure_formats(formats)
    return (*_DATA_FILES, *(f"{stem}.{ext}" for stem in _FIGURE_FUNCTIONS for ext in formats))


def _clean(x):
    """JSON-safe copy: NaN and inf become None."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def reproduce(out, scenario=None, fit: bool = True, progress: bool = True,
              formats=("png",), dpi: float = DEFAULT_DPI, engine: str = "kernel") -> dict:
    """Run the reproduction and write its files into the folder ``out``.

    Writes ``scenario.json`` (the fitted scenario, readable by
    :func:`p3rlib.p3r.scenario.load_scenario`), ``abrupt.csv``, ``smooth.csv``
    (the layout of :mod:`p3rlib.p3r.io`: a units row, times to 12 digits),
    ``scorecard.json``, ``scorecard.md`` and the four figures in each of
    ``formats`` (:func:`output_files`; :data:`FILES` for PNG only). All or
    nothing, by the rules of :mod:`p3rlib.files`: every target is checked before
    the computation starts, and the files replace those in ``out`` only once all
    of them are written; on an error ``out`` is as it was. Other files in
    ``out`` are left alone.

    Parameters
    ----------
    out : path
        The folder to write into (created if missing).
    scenario : path, dict, Scenario or None
        The start scenario (:func:`~p3rlib.p3r.scenario.load_scenario`).
    fit : bool
        Fit ``q_A0`` and ``v_A`` to the paper's event times first.
    progress : bool
        tqdm progress bars (on stderr) over the fit, the dt study and the figures.
    formats : str or iterable of str
        Figure formats, from ``png``, ``pdf`` and ``svg`` (``"png,pdf"`` works too).
    dpi : float
        Dots per inch of the PNG figures (and of anything rasterized in a PDF or
        SVG), 10 to 600 (:mod:`p3rlib.cli.options`).
    engine : {"kernel", "stepper", "generic"}
        What runs every simulation (:func:`~p3rlib.p3r.simulation.default_engine`):
        the float kernel, or the generic arm loop (the same numbers, slower).

    Raises
    ------
    ValueError
        A bad ``formats`` or ``dpi`` (checked before anything is computed or written).
    p3rlib.files.OutputError
        ``out`` is not a folder, or one of the files cannot be written there.

    Returns
    -------
    dict
        A summary: the fitted parameters, the event times (reproduced, and those
        the paper reports), the figure formats and dpi, and the file names.

    Examples
    --------
    >>> import tempfile
    >>> summary = reproduce(tempfile.mkdtemp(), fit=False, progress=False)
    >>> sorted(summary["files"])[:3]
    ['abrupt.csv', 'fig3_positions.png', 'fig4_velocities.png']
    >>> summary["formats"], summary["dpi"]
    (['png'], 200.0)
    """
    formats = figure_formats(formats)
    dpi = check_dpi(dpi)
    if engine not in ENGINES:
        raise ValueError(f"engine must be 'kernel', 'stepper' or 'generic', got {engine!r}")
    out = output_folder(out)
    names = output_files(formats)
    with OutputFiles([out / name for name in names]) as staged, default_engine(engine):
        scenario = load_scenario(scenario)
        reproduce_work(scenario, fit, engine)  # the whole run's steps, before the first one
        summary = _reproduce(out, {name: staged[out / name] for name in names}, scenario, fit,
                             progress, dpi)
    return {**summary, "engine": engine}


def _figure_bar(total: int, progress: bool):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="figures", unit="file", leave=False, disable=not progress)


def _reproduce(out, paths, scenario, fit, progress, dpi=DEFAULT_DPI):
    sc = load_scenario(scenario)  # the whole run's steps, before the first of them
    fr = fit_reconstruction(sc, progress=progress) if fit else None
    if fr is not None:
        sc = fr.scenario
    abrupt, smooth = simulate(sc, "abrupt"), simulate(sc, "smooth")
    score = scorecard(abrupt, smooth, fitted=fr is not None)
    choices = reconstruction_choices(sc, fr)
    cont = continuity_table(abrupt, smooth)
    dts = dt_study(sc, progress=progress)
    try:
        hyps = peak_hypotheses(sc)
    except ValueError:  # no abrupt switch in this run: nothing to test
        hyps = None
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
            "dt_study": dts, "falsification": hyps,
            "fit": None if fr is None else {"targets": fr.targets, "achieved": fr.achieved,
                                            "residuals": fr.residuals,
                                            "grid_events": fr.grid_events,
                                            "evaluations": fr.evaluations}}
    put("scorecard.json", json.dumps(_clean(card), indent=2) + "\n")
    put("scorecard.md", scorecard_markdown(score, choices, cont, dts, fr, hyps))
    figures = [(name, _FIGURE_FUNCTIONS[name.rsplit(".", 1)[0]], name.rsplit(".", 1)[1])
               for name in paths if name not in _DATA_FILES]
    with _figure_bar(len(figures), progress) as bar:
        drawn, fig = None, None
        for name, fn, ext in figures:  # each figure is drawn once, saved in every format
            bar.set_postfix_str(name)
            if fn is not drawn:
                drawn, fig = fn, fn(abrupt, smooth)
            fig.savefig(paths[name], format=ext, dpi=dpi)
            files.append(name)
            bar.update()
    formats = list(dict.fromkeys(ext for _, _, ext in figures))
    rows = score[:4]
    # JSON-safe: an event the run never reaches is null, never a bare NaN
    return _clean({"q_A0": sc.q_A0, "v_A": sc.v_A, "fitted": fr is not None,
                   "events": {r["quantity"]: r["reproduced"] for r in rows},
                   "paper_events": {r["quantity"]: r["reported"] for r in rows},
                   "abrupt_peak_pr_acceleration": score[4]["reproduced"],
                   "paper_abrupt_peak_pr_acceleration": score[4]["reported"],
                   "formats": formats, "dpi": dpi, "files": files})
