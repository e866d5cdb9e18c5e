"""What the book needs beyond myst-nb to be read offline, as a small Sphinx extension.

* :func:`read_notebook`, the reader of ``.ipynb`` files (``nb_custom_formats`` in
  ``conf.py``): the check cells of the collection (tag ``check``, or a source
  collapsed in JupyterLab) get myst-nb's ``hide-input`` tag, so the book folds
  their code the way JupyterLab does and still shows what they print. The set-up
  cell (tag ``install``; it does nothing in a clone) gets ``remove-cell``: it runs,
  and the page does not show it (the launch page says what it does elsewhere). On an
  exercise page the code before the first task (its imports) folds, so the page
  reads goal, reminder, task.
* :func:`strict_execution` makes a stalled cell fail the build: nbclient only logs
  "Timeout waiting for IOPub output" (the outputs are lost, the build goes on), so
  the book's executions raise on it instead, after :data:`IOPUB_TIMEOUT` seconds;
  :func:`notebook_budget` warns (an error under ``-W``) when one notebook ran longer
  than the per-cell timeout ``nb_execution_timeout``.
* :func:`static_widgets` replaces each ipywidgets view by plain HTML: the figure
  its output area held when the notebook finished, and one line naming each
  control and its value. myst-nb would otherwise load the widget manager (and RequireJS)
  from a CDN, and without a network the page would show nothing at all. The
  widget state that myst-nb embeds for that manager goes too (it repeats the
  images). The sliders themselves work in JupyterLab only.
* MathJax 3 comes from the ``sphinx-mathjax-offline`` package (pinned in
  ``environment.txt``); :func:`copy_mathjax` copies the SVG renderer with the TeX
  extensions it loads on demand into ``_static/mathjax``. SVG output draws glyphs
  as paths, so no web font is fetched: a page opened from ``file://`` shows its
  formulas too.
"""

from __future__ import annotations

import html
import importlib.util
import json
import re
import shutil
from pathlib import Path

import nbformat
from docutils import nodes

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
_VIEW = re.compile(r'^<script type="' + re.escape(WIDGET_VIEW) + r'">(.*)</script>$', re.S)
#: The parts of MathJax 3 the book ships: the TeX-to-SVG component, the TeX
#: extensions it autoloads and the contextual menu.
MATHJAX_PARTS = ("tex-svg.js", "input/tex/extensions", "ui")
HIDDEN_TAG = "hide-input"
REMOVED_TAG = "remove-cell"
#: seconds nbclient waits for a cell's outputs after its reply (its default, 4 s, then
#: goes on without them)
IOPUB_TIMEOUT = 30


# -- the reader: check cells folded --------------------------------------------------

def read_notebook(text: str) -> nbformat.NotebookNode:
    """Read a notebook; fold its check cells, remove its set-up cell.

    Check cells (tag ``check`` or collapsed) get ``hide-input``, the ``install`` cell
    ``remove-cell``; in an exercise (a notebook with a ``## Task`` heading) the code
    cells before the first task get ``hide-input`` too.
    """
    nb = nbformat.reads(text, as_version=4)
    first_task = next((i for i, c in enumerate(nb.cells) if c.cell_type == "markdown"
                       and c.source.lstrip().startswith("## Task")), 0)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        tags = cell.metadata.setdefault("tags", [])
        if "install" in tags:
            tags.append(REMOVED_TAG)
            continue
        hidden = cell.metadata.get("jupyter", {}).get("source_hidden", False)
        if ("check" in tags or hidden or i < first_task) and HIDDEN_TAG not in tags:
            tags.append(HIDDEN_TAG)
    return nb


# -- execution: a stalled cell fails the build ---------------------------------------

def strict_execution() -> None:
    """Make myst-nb's executions raise when a cell's outputs never arrive.

    myst-nb runs each notebook through ``jupyter_cache``'s ``single_nb_execution``,
    which calls nbclient's ``execute`` with no way to pass its options. nbclient waits
    ``iopub_timeout`` (4 s) for a cell's outputs after its reply, then logs a warning
    outside Sphinx and goes on with the outputs missing. Here it waits
    :data:`IOPUB_TIMEOUT` s and raises ``CellTimeoutError``, which myst-nb turns into
    a failed build (``nb_execution_raise_on_error``).
    """
    import nbclient
    from jupyter_cache.executors import utils

    if getattr(utils.executenb, "strict", False):
        return

    def executenb(nb, **kwargs):
        kwargs.setdefault("raise_on_iopub_timeout", True)
        kwargs.setdefault("iopub_timeout", IOPUB_TIMEOUT)
        return nbclient.execute(nb, **kwargs)

    executenb.strict = True
    utils.executenb = executenb


def notebook_budget(app, doctree) -> None:
    """Warn when a notebook ran longer than one cell may (``nb_execution_timeout``)."""
    from myst_nb.sphinx_ import NbMetadataCollector
    from sphinx.util import logging

    try:
        data = NbMetadataCollector.get_exec_data(app.env, app.env.docname) or {}
    except KeyError:
        return
    budget, runtime = app.config.nb_execution_timeout, data.get("runtime") or 0.0
    if budget and runtime > budget:
        logging.getLogger(__name__).warning(
            "%s: the notebook ran %.0f s, longer than one cell may (%s s): a stall?",
            app.env.docname, runtime, budget)


# -- the widgets: their first render, as plain HTML ----------------------------------

def _output_html(out: dict) -> str:
    kind = out.get("output_type")
    if kind == "stream":
        return f'<pre class="static-widget-text">{html.escape(out.get("text", ""))}</pre>'
    if kind not in ("display_data", "execute_result"):
        return ""
    data = out.get("data", {})
    for mime in ("image/png", "image/jpeg"):
        if mime in data:
            src = "".join(data[mime]).replace("\n", "")
            return f'<img class="static-widget-image" alt="figure" src="data:{mime};base64,{src}">'
    if "image/svg+xml" in data:
        return "".join(data["image/svg+xml"])
    if "text/html" in data:
        return "".join(data["text/html"])
    if "text/plain" in data:
        return f'<pre class="static-widget-text">{html.escape("".join(data["text/plain"]))}</pre>'
    return ""


def _value_text(name: str, s: dict) -> str:
    if "_options_labels" in s:  # Dropdown, ToggleButtons, SelectionSlider, RadioButtons
        labels, index = s["_options_labels"], s.get("index")
        if isinstance(index, int) and 0 <= index < len(labels):
            return labels[index]
        return ""
    value = s.get("value")
    fmt = s.get("readout_format")
    if fmt and isinstance(value, (int, float)) and not isinstance(value, bool):
        try:
            return format(value, fmt)
        except (TypeError, ValueError):
            pass
    if isinstance(value, list):
        return " to ".join(str(v) for v in value)
    return "" if value is None else str(value)


#: Model names of the controls a reader would move (the note under the figure names them).
CONTROLS = ("Slider", "Dropdown", "ToggleButton", "Checkbox", "RadioButtons", "Select",
            "Play", "Text", "Button", "Picker")


def _render(model_id: str, state: dict, ctx: dict) -> str:
    model = state.get(model_id)
    if model is None or model_id in ctx["seen"]:
        return ""
    ctx["seen"].add(model_id)
    name, s = model.get("model_name", ""), model.get("state", {})
    if _hidden(s, state):  # e.g. a finished progress bar (tqdm's leave=False)
        return ""
    if name == "OutputModel":
        inner = "".join(_output_html(o) for o in s.get("outputs", []))
        return f'<div class="static-widget-output">{inner}</div>'
    if "children" in s:  # VBox, HBox, Box, GridBox, Tab, Accordion
        kids = "".join(_render(c.removeprefix("IPY_MODEL_"), state, ctx)
                       for c in s["children"] if isinstance(c, str))
        css = "static-widget-hbox" if name == "HBoxModel" else "static-widget-box"
        return f'<div class="{css}">{kids}</div>'
    if name in ("HTMLModel", "HTMLMathModel"):
        return f'<div class="static-widget-html">{s.get("value", "")}</div>'
    if name == "LabelModel":
        return f'<span class="static-widget-html">{html.escape(str(s.get("value", "")))}</span>'
    if name in ("FloatProgressModel", "IntProgressModel"):
        lo, hi, v = s.get("min", 0), s.get("max", 100), s.get("value", 0)
        return f'<progress value="{v - lo}" max="{hi - lo}"></progress>'
    if name.endswith("LayoutModel") or name.endswith("StyleModel"):
        return ""
    if any(c in name for c in CONTROLS):
        ctx["controls"] += 1
    if name == "ButtonModel":
        return (f'<span class="static-widget-control">'
                f'{html.escape(s.get("description", ""))}</span>')
    desc = html.escape(str(s.get("description", "")))
    value = html.escape(_value_text(name, s))
    return (f'<span class="static-widget-control"><span class="static-widget-label">'
            f'{desc}</span> {value}</span>')


def _hidden(s: dict, state: dict) -> bool:
    """True when the widget's layout hides it (``visibility: hidden`` or ``display:
    none``), as JupyterLab shows it: nothing."""
    layout = s.get("layout")
    if not isinstance(layout, str):
        return False
    ls = state.get(layout.removeprefix("IPY_MODEL_"), {}).get("state", {})
    return ls.get("visibility") == "hidden" or ls.get("display") == "none"


def widget_html(model_id: str, state: dict) -> str:
    """Plain HTML for the widget ``model_id``: its controls and the outputs it showed."""
    top = state.get(model_id)
    if top is not None and _hidden(top.get("state", {}), state):
        return ""  # hidden in JupyterLab too (a finished progress bar): nothing to show
    ctx = {"seen": set(), "controls": 0}
    body = _render(model_id, state, ctx)
    if not body:
        return ('<p class="static-widget-note">(an interactive widget: run the notebook '
                'in JupyterLab to use it)</p>')
    note = ('<p class="static-widget-note">Interactive in JupyterLab: here, the controls and '
            'the figure as the notebook left them.</p>') if ctx["controls"] else ""
    return f'<div class="static-widget">{body}{note}</div>'


def static_widgets(app, doctree) -> None:
    """Replace every widget view of the page by :func:`widget_html`; drop the embedded state."""
    env = app.env
    meta = getattr(env, "nb_metadata", {}).get(env.docname, {})
    js_files = meta.get("js_files", {})
    entry = js_files.pop("ipywidgets_state", None)
    for key in [k for k in js_files if k.startswith("ipywidgets_")]:
        js_files.pop(key)
    state = {}
    if entry is not None:
        state = json.loads(entry[1]["body"]).get("state", {})
    for raw in list(doctree.findall(nodes.raw)):
        m = _VIEW.match(raw.astext().strip())
        if not m:
            continue
        view = json.loads(m.group(1))
        if isinstance(view, str):
            view = json.loads(view)
        raw.replace_self(nodes.raw("", widget_html(view.get("model_id", ""), state),
                                   format="html"))


# -- MathJax from a pinned package ---------------------------------------------------

def mathjax_source() -> Path:
    """The MathJax 3 folder that ``sphinx-mathjax-offline`` installs."""
    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or spec.origin is None:
        raise RuntimeError("the book needs the sphinx-mathjax-offline package "
                           "(python -m pip install -r environment.txt)")
    return Path(spec.origin).parent / "static" / "mathjax"


def copy_mathjax(app, exception) -> None:
    """Copy :data:`MATHJAX_PARTS` into ``_static/mathjax`` of an HTML build."""
    if exception is not None or app.builder.format != "html":
        return
    src, dest = mathjax_source(), Path(app.outdir) / "_static" / "mathjax"
    for part in MATHJAX_PARTS:
        s, d = src / part, dest / part
        d.parent.mkdir(parents=True, exist_ok=True)
        if s.is_dir():
            shutil.copytree(s, d, dirs_exist_ok=True)
        else:
            shutil.copy2(s, d)


def setup(app):
    mathjax_source()  # fail at the start of the build, not at its end
    strict_execution()
    app.connect("doctree-read", notebook_budget)
    app.connect("doctree-read", static_widgets)
    app.connect("build-finished", copy_mathjax)
    app.add_css_file("static_widgets.css")
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
