"""What the book needs beyond myst-nb to be read offline, as a small Sphinx extension.

* :func:`read_notebook`, the reader of ``.ipynb`` files (``nb_custom_formats`` in
  ``conf.py``): the check cells of the collection (tag ``check``, or a source
  collapsed in JupyterLab) get myst-nb's ``hide-input`` tag, so the book folds
  their code the way JupyterLab does and still shows what they print.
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


# -- the reader: check cells folded --------------------------------------------------

def read_notebook(text: str) -> nbformat.NotebookNode:
    """Read a notebook; tag its check cells ``hide-input``."""
    nb = nbformat.reads(text, as_version=4)
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        tags = cell.metadata.setdefault("tags", [])
        hidden = cell.metadata.get("jupyter", {}).get("source_hidden", False)
        if ("check" in tags or hidden) and HIDDEN_TAG not in tags:
            tags.append(HIDDEN_TAG)
    return nb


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
    app.connect("doctree-read", static_widgets)
    app.connect("build-finished", copy_mathjax)
    app.add_css_file("static_widgets.css")
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
