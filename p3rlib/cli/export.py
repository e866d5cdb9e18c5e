"""The executed collection as HTML: ``python -m p3rlib export --out DIR``.

Every notebook of ``notebooks/`` and ``notebooks/exercises/`` (the student
release; the nbgrader sources of ``notebooks/course/`` are the solutions and are
left out) is executed in its own folder, as Jupyter would run it, and written as
one HTML page: ``DIR/<name>.html`` and ``DIR/exercises/<name>.html``, figures
embedded. Links between notebooks (``[08](08_reproduce_figures_3_to_6.ipynb)``)
are pointed to the pages. The pages load MathJax from its CDN, as nbconvert's own
pages do, so formulas need a connection; everything else reads offline.

nbconvert does the work, in this process (its execution engine, nbclient, on a
kernel of this interpreter; then its HTML exporter): it comes with JupyterLab (the
``notebooks`` extra), and without it the export stops with a one-line message. Each
notebook is executed first, so a failing cell is reported from its error output
(``ValueError: ...``), then the executed notebooks are converted to HTML.

The pages are written by the rules of :mod:`p3rlib.files`: every target is
checked before the first notebook runs, and the pages appear only once every
notebook has run; a failing cell is a one-line error that writes nothing.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

from ..files import OutputFiles, output_folder, quote, read_capped, shorten

__all__ = ["FOLDERS", "default_notebooks", "find_notebooks", "export_html"]

#: Largest notebook read, in bytes: the collection's are stored without outputs (tens of
#: kilobytes); an executed one with its figures is a few megabytes.
MAX_NOTEBOOK_BYTES = 100 * 2**20
#: The folders exported, relative to the notebooks folder ("" is the folder itself).
FOLDERS = ("", "exercises")
#: A relative link to a notebook in Markdown or HTML: ``](name.ipynb`` or ``href="x.ipynb``.
_LINK = re.compile(r"(\]\(|href=[\"'])(?![a-z][a-z0-9+.-]*:|/)([^)\"'#\s]+)\.ipynb(?=[)#\"'])")
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
def missing_nbconvert() -> str:
    """What to install for ``export``, for the install at hand.

    A clone (``environment.txt`` next to the package) installs its pinned environment;
    an installed wheel has no such file, and its ``notebooks`` extra brings nbconvert.

    Examples
    --------
    >>> missing_nbconvert().startswith("export needs nbconvert")
    True
    """
    clone = Path(__file__).resolve().parents[2]
    if (clone / "environment.txt").is_file() and (clone / "pyproject.toml").is_file():
        how = "python -m pip install -r environment.txt"
    else:
        how = 'python -m pip install "p3rlib[notebooks]"'
    return f"export needs nbconvert, which comes with the notebooks' tools: {how}"


def default_notebooks() -> Path | None:
    """The ``notebooks/`` folder of the clone this package runs from, or of the working folder.

    ``None`` when neither exists (an installed copy run elsewhere: pass the folder).

    Examples
    --------
    >>> folder = default_notebooks()
    >>> folder is None or (folder / "00_index.ipynb").is_file()
    True
    """
    for candidate in (Path(__file__).resolve().parents[2] / "notebooks",
                      Path.cwd() / "notebooks"):
        if (candidate / "00_index.ipynb").is_file():
            return candidate
    return None


def find_notebooks(root=None, only=None) -> list[Path]:
    """The notebooks :func:`export_html` runs, relative to ``root``, in reading order.

    Parameters
    ----------
    root : path or None
        The notebooks folder (default: :func:`default_notebooks`).
    only : iterable of str or None
        Names to keep (``"00_index"`` or ``"exercises/ex01_compute_a_screw"``,
        with or without ``.ipynb``); ``None`` keeps them all.

    Raises
    ------
    ValueError
        ``root`` holds no notebooks, or a name of ``only`` is not one of them.

    Examples
    --------
    >>> [str(p) for p in find_notebooks(only=["00_index", "ex01_compute_a_screw"])]
    ['00_index.ipynb', 'exercises/ex01_compute_a_screw.ipynb']
    >>> try:
    ...     find_notebooks(only=["99_nothing"])
    ... except ValueError as e:
    ...     print(str(e)[:54])
    no notebook named '99_nothing' in the notebooks folder
    """
    root = _root(root)
    found = [Path(sub) / p.name for sub in FOLDERS
             for p in sorted((root / sub).glob("*.ipynb"))]
    if not found:
        raise ValueError(f"no notebooks in {root}; give the notebooks folder with --notebooks")
    if only is None:
        return found
    keys = {}
    for p in found:
        keys[str(p.with_suffix(""))] = p
        keys.setdefault(p.stem, p)
    chosen = []
    for name in only:
        key = str(name).strip().removesuffix(".ipynb")
        if key not in keys:
            raise ValueError(f"no notebook named {shorten(repr(str(name).strip()), 80)} in "
                             "the notebooks "
                             "folder or its exercises/ (names such as 00_index or "
                             "exercises/ex01_compute_a_screw)")
        if keys[key] not in chosen:
            chosen.append(keys[key])
    if not chosen:
        raise ValueError("--only names no notebook")
    return [p for p in found if p in chosen]


def _root(root) -> Path:
    if root is None:
        root = default_notebooks()
        if root is None:
            raise ValueError("no notebooks folder here; run from the clone or give it with "
                             "--notebooks")
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"--notebooks {quote(root)} is not a folder")
    return root


def _link_pages(nb: dict) -> None:
    """Point relative links to other notebooks at their pages (``nb`` is the notebook's
    JSON, where a cell's source is a string or a list of lines)."""
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "markdown":
            source = cell.get("source", "")
            text = "".join(source) if isinstance(source, list) else source
            cell["source"] = _LINK.sub(r"\1\2.html", text)


def _one_line(text) -> str:
    lines = [s.strip() for s in _ANSI.sub("", str(text)).splitlines() if s.strip()]
    line = lines[0] if lines else ""
    return line if len(line) <= 300 else line[:297] + "..."


def _failed(rel: str, error: Exception) -> ValueError:
    """The one-line error of a notebook nbconvert could not run (a timeout, a dead
    kernel, a file that is not a notebook)."""
    return ValueError(f"{rel}: nbconvert failed: {type(error).__name__}: {_one_line(error)}")


def _execute(path: Path, rel: str, timeout: float, scratch: Path | None = None):
    """``path`` executed in its own folder on a kernel of this interpreter (whatever
    kernel label the notebook carries): the executed notebook, or a one-line ValueError.

    nbconvert's execution engine (nbclient) runs in this process, in a thread of its
    own: nbclient replaces the SIGINT and SIGTERM handlers of the main thread while a
    notebook runs (and leaves SIGTERM at its default after), which would turn Ctrl-C
    into "DeadKernelError" and SIGTERM into a kill that leaves files behind. Outside
    the main thread it installs none, so p3rlib's handlers stay; when one of them stops
    the export, the kernel is killed and the thread ends. Only the kernel starts per
    notebook; its own output and log lines go nowhere, off the progress bar. The
    kernel's connection file goes into ``scratch`` (the staging folder) when given.
    """
    import nbformat
    from nbclient import NotebookClient

    text = read_capped(path, MAX_NOTEBOOK_BYTES, "notebook")  # a link to /dev/zero, say
    try:
        nb = nbformat.reads(text, as_version=4)
    except Exception as e:  # not JSON, not a notebook
        raise _failed(rel, e) from None
    client = NotebookClient(nb, timeout=max(1, math.ceil(timeout)), kernel_name="python3",
                            allow_errors=True, resources={"metadata": {"path": str(path.parent)}})
    if scratch is not None:  # the connection file where a kill -9 leaves nothing for good
        client.create_kernel_manager()
        # numbered, not named after the notebook (whose name may be 255 bytes already)
        client.km.connection_file = str(scratch / f"kernel-{len(os.listdir(scratch))}.json")
    failure: list[BaseException] = []

    def run() -> None:
        try:
            client.execute(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        except BaseException as e:  # noqa: BLE001 - handed to the main thread
            failure.append(e)

    worker = threading.Thread(target=run, name=f"p3rlib-export {rel}", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.2)  # a signal's handler runs in the main thread meanwhile
    except BaseException:  # Ctrl-C, SIGTERM: stop the kernel, let the thread end
        _kill_kernel(client)
        worker.join(10)
        raise
    if failure:
        e = failure[0]
        if not isinstance(e, Exception):
            raise e
        raise _failed(rel, e) from None  # a cell that timed out, a kernel that died
    for cell in nb.get("cells", []):
        for output in cell.get("outputs", []):
            if output.get("output_type") == "error":
                raise ValueError(f"{rel}: a cell failed: {output.get('ename')}: "
                                 f"{_one_line(output.get('evalue', ''))}")
    return nb


def _kill_kernel(client) -> None:
    """Kill the kernel of ``client`` (and its process group), if it has one running."""
    provisioner = getattr(getattr(client, "km", None), "provisioner", None)
    pid = getattr(getattr(provisioner, "process", None), "pid", None) or getattr(
        provisioner, "pid", None)
    if not pid:
        return
    with contextlib.suppress(OSError):
        if os.getpgid(pid) == pid:  # a session of its own: its children go too
            os.killpg(pid, signal.SIGKILL)
        else:
            os.kill(pid, signal.SIGKILL)


def export_html(out, root=None, only=None, progress: bool = True,
                timeout: float = 600.0) -> list[str]:
    """Execute the notebooks and write each as an HTML page into the folder ``out``.

    Parameters
    ----------
    out : path
        The folder of the pages (created if missing); ``exercises/`` goes below it.
    root : path or None
        The notebooks folder (default: :func:`default_notebooks`).
    only : iterable of str or None
        Export only these notebooks (see :func:`find_notebooks`).
    progress : bool
        A tqdm progress bar over the notebooks, on stderr.
    timeout : float
        Seconds a cell may run before the export stops (rounded up to whole seconds).

    Returns
    -------
    list of str
        The pages written, relative to ``out``.

    Raises
    ------
    ValueError
        nbconvert is missing, a name of ``only`` is unknown, or a notebook fails
        (the message names it and the cell's error, on one line); nothing is
        written then.
    p3rlib.files.OutputError
        ``out`` or a page cannot be written.

    Examples
    --------
    >>> import tempfile
    >>> export_html(tempfile.mkdtemp(), only=["00_index"], timeout=0)
    Traceback (most recent call last):
        ...
    ValueError: timeout must be a positive number of seconds, got 0
    """
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not (
            0 < timeout < float("inf")):
        raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
    out = output_folder(out)
    notebooks = find_notebooks(root, only)
    root = _root(root)
    if importlib.util.find_spec("nbconvert") is None:
        raise ValueError(missing_nbconvert())
    from tqdm.auto import tqdm

    pages = [str(p.with_suffix(".html")) for p in notebooks]
    # the pages go straight into the staging folder (no other temporary folder: what a
    # kill -9 leaves, the next run into the same folder removes)
    with OutputFiles([out / page for page in pages]) as staged:
        with tqdm(total=len(notebooks) + 1, desc="export", unit="step", leave=False,
                  file=sys.stderr, disable=not progress) as bar:
            executed = {}
            for rel in notebooks:
                bar.set_postfix_str(str(rel))
                executed[rel] = nb = _execute(root / rel, str(rel), timeout, staged.scratch())
                _link_pages(nb)
                bar.update()
            bar.set_postfix_str("HTML pages")
            from nbconvert import HTMLExporter

            exporter = HTMLExporter()
            for rel, nb in executed.items():
                try:
                    body, _ = exporter.from_notebook_node(nb)
                except Exception as e:  # pragma: no cover - nbconvert's own failure
                    raise ValueError(f"nbconvert could not write the HTML page of {rel}: "
                                     f"{type(e).__name__}: {_one_line(e)}") from None
                staged[out / rel.with_suffix(".html")].write_text(body, encoding="utf-8")
            bar.update()
    return pages
