"""The course's preprocessors for ``nbgrader autograde`` (nbgrader_config.py lists them).

* :class:`RestoreTests` (sanitizing, before nbgrader's OverwriteCells): silences
  OverwriteCells' checksum warning for test cells that are as released.
* :class:`HideTests` (sanitizing, after nbgrader's OverwriteCells): the hidden blocks
  of the test cells are taken out before the kernel runs the submission, so the
  expected values never enter the student's kernel. The visible checks still run
  there and their feedback stays in the notebook.
* :class:`RobustExecute` (instead of nbgrader's Execute): a cell that does not finish
  in time (even a loop that swallows KeyboardInterrupt) or a kernel that dies ends
  the kernel's run of that notebook with one line in the log naming the student;
  the notebook is still graded. nbgrader would otherwise drop the notebook (0
  points) and exit 1. The kernel runs in a private copy of the submission's folder,
  outside the course, with an environment that does not name the course folder: a
  relative path (``../../../source``, ``../../../gradebook.db``, ``../../<student>``)
  finds nothing of the course. Where the machine allows it, the kernel also runs in
  the OS sandbox of :mod:`grading.sandbox`, in which the course folder is empty, so
  an absolute path finds nothing either.
* :class:`VerifyGrades` (before SaveAutoGrades): each test cell's points come from
  :mod:`grading.judge`, which re-runs the submission's cells in a fresh process
  and judges the answers in another one, never from what the kernel displayed or
  printed on stderr. The judge needs only the student's cells, so
  :class:`RobustExecute` sends it the request when the kernel starts, and the two run
  side by side (VerifyGrades asks again if the cells are not the ones sent). It also
  scans the student's cells (:mod:`grading.scan`) and appends one line per notebook
  (with its seconds from the kernel's start) to ``grading_report.jsonl`` in the course
  folder.
"""

from __future__ import annotations

import atexit
import json
import os
import re
import select
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from jupyter_client.manager import AsyncKernelManager
from nbformat import NotebookNode
from nbgrader.preprocessors import Execute, NbGraderPreprocessor
from traitlets import Bool, Integer, Unicode

from . import policy, sandbox, scan

COURSE = Path(__file__).resolve().parent.parent
HIDDEN = re.compile(r"### BEGIN HIDDEN TESTS\n.*?### END HIDDEN TESTS\n?", re.S)
REPORT = COURSE / "grading_report.jsonl"
#: the grader's environment, as nbgrader started (RobustExecute swaps os.environ for the
#: kernel's while a kernel starts; the judge is started from this one)
_GRADER_ENV = dict(os.environ)


def _meta(cell) -> dict:
    return cell.metadata.get("nbgrader", {})


def _who(resources) -> str:
    info = resources.get("nbgrader", {})
    return f"{info.get('student', '?')}/{info.get('assignment', '?')}/{info.get('notebook', '?')}"


def _released(source: str) -> list[str]:
    """A test cell's source as the release has it: hidden blocks out, blank lines out."""
    return [line.rstrip() for line in HIDDEN.sub("", source).split("\n") if line.strip()]


class RestoreTests(NbGraderPreprocessor):
    """Put the source's test cells back where the submission has them as released.

    nbgrader's OverwriteCells compares each read-only cell with the source's and warns
    "Attribute 'checksum' ... has changed!" when they differ, which every test cell
    with hidden tests does (the release has them removed). Run before it, this puts
    the source's version into each test cell whose text is still the released one, so
    that the warning is left for the cells a student really changed.
    """

    def preprocess(self, nb, resources):
        from nbgrader.api import Gradebook, MissingEntry

        info = resources["nbgrader"]
        with Gradebook(info["db_url"]) as gb:
            for cell in nb.cells:
                meta = _meta(cell)
                if cell.cell_type != "code" or not (meta.get("grade") and meta.get("locked")):
                    continue
                try:
                    src = gb.find_source_cell(meta["grade_id"], info["notebook"],
                                              info["assignment"])
                except MissingEntry:
                    continue
                if _released(src.source) == _released(cell.source):
                    cell.source = src.source
        return nb, resources


class HideTests(NbGraderPreprocessor):
    """Take the hidden blocks out of the test cells before the kernel runs them."""

    def preprocess_cell(self, cell, resources, index):
        if cell.cell_type == "code" and _meta(cell).get("grade"):
            cell.source = HIDDEN.sub("", cell.source).strip("\n")
        return cell, resources


class SandboxedKernelManager(AsyncKernelManager):
    """A kernel manager that starts the kernel in the OS sandbox (:mod:`grading.sandbox`)."""

    def format_kernel_cmd(self, extra_arguments=None):
        return sandbox.wrap(super().format_kernel_cmd(extra_arguments))


class RobustExecute(Execute):
    """nbgrader's Execute that never loses a notebook to a stuck cell or a dead kernel."""

    raise_on_iopub_timeout = Bool(False).tag(config=True)
    iopub_timeout = Integer(4).tag(config=True)
    #: the kernel is killed when the notebook has run: nothing in a graded kernel needs a
    #: graceful end, and a kernel stuck in a loop that swallows interrupts would keep a
    #: graceful shutdown waiting for its whole grace period (5 s)
    shutdown_kernel = Unicode("immediate").tag(config=True)

    def _async_handle_timeout(self, timeout, cell=None):
        self._stuck = True
        return super()._async_handle_timeout(timeout, cell)

    def preprocess_cell(self, cell, resources, index):
        if getattr(self, "_stuck", False) or getattr(self, "_dead", False):
            if cell.cell_type == "code":
                cell.outputs = []
            return cell, resources
        try:
            return super().preprocess_cell(cell, resources, index)
        except Exception as e:  # noqa: BLE001 - a dead kernel, a lost channel
            self._dead = True
            self.log.error("%s: the kernel stopped at cell %d (%s: %s); the notebook is "
                           "graded from its cells all the same", _who(resources), index,
                           type(e).__name__, str(e)[:200])
            return cell, resources

    def preprocess(self, nb, resources=None, km=None):
        self._stuck = self._dead = False
        resources = {} if resources is None else resources
        resources["p3r_started"] = time.monotonic()
        info = resources.get("nbgrader", {})
        if "assignment" in info:   # the judge grades while the kernel runs (VerifyGrades)
            resources["p3r_judge"] = submit_judge(info["assignment"], info["notebook"],
                                                  student_cells(nb))
        metadata = resources.setdefault("metadata", {})
        folder = metadata.get("path")
        with tempfile.TemporaryDirectory(prefix="p3r-kernel-", ignore_cleanup_errors=True) as tmp:
            # the kernel's working folder: a copy of the submission's own folder, in a
            # temporary folder of its own (not autograded/<student>/<assignment>/)
            private = Path(tmp) / "submission"
            if folder and Path(folder).is_dir():
                shutil.copytree(folder, private, symlinks=True)
            else:
                private.mkdir()
            metadata["path"] = str(private)
            saved = dict(os.environ)   # the kernel inherits this process's environment
            os.environ.clear()
            os.environ.update(_kernel_env(saved, str(private)))
            if sandbox.status() is None:
                self.kernel_manager_class = SandboxedKernelManager
            try:
                nb, resources = super().preprocess(nb, resources, km)
            except Exception as e:  # noqa: BLE001 - the kernel could not be started or stopped
                self.log.error("%s: running the notebook failed (%s: %s); it is graded from "
                               "its cells all the same", _who(resources), type(e).__name__,
                               str(e)[:200])
            finally:
                os.environ.clear()
                os.environ.update(saved)
                metadata["path"] = folder
        if self._stuck:
            self.log.error("%s: a cell did not finish within %s s even after an interrupt; "
                           "the cells after it were not run in the kernel (grading does not "
                           "need them)", _who(resources), self.timeout)
        return nb, resources


def _kernel_env(environ, private: str) -> dict:
    """``environ`` for a submission's kernel: the shell's record of the working folder
    (``PWD``, ``OLDPWD``) is the private folder, and no variable names the course."""
    course = str(COURSE)
    env = {k: v for k, v in environ.items() if course not in v}
    env.pop("OLDPWD", None)
    env["PWD"] = private
    return env


def student_cells(nb) -> list[tuple[str, str]]:
    """(label, source) of every code cell the student wrote (not the locked or test ones)."""
    cells = []
    for index, cell in enumerate(nb.cells):
        meta = _meta(cell)
        if cell.cell_type != "code" or meta.get("grade") or meta.get("locked"):
            continue
        label = (f"answer cell {meta['grade_id']}" if meta.get("solution")
                 else f"cell {index + 1}")
        cells.append((label, cell.source))
    return cells


def _plain_python(source: str) -> str:
    """The cell as Python (IPython's magics and ! lines turned into calls)."""
    try:
        from IPython.core.inputtransformer2 import TransformerManager

        return TransformerManager().transform_cell(source)
    except Exception:  # noqa: BLE001 - leave it as it is; a syntax error is skipped later
        return source


class _Judge:
    """One ``python -m grading.judge --serve`` for the whole nbgrader run (it keeps each
    source notebook's set-up and expected values between submissions)."""

    proc = None
    pool = None

    @classmethod
    def ask(cls, request: dict, timeout: float) -> dict:
        for attempt in range(2):
            if cls.proc is None or cls.proc.poll() is not None:
                env = dict(_GRADER_ENV)
                env["PYTHONPATH"] = os.pathsep.join(
                    [str(COURSE), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
                env["MPLBACKEND"] = "Agg"
                cls.proc = subprocess.Popen(
                    [sys.executable, "-m", "grading.judge", "--serve"], cwd=str(COURSE),
                    env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                    stderr=subprocess.DEVNULL, text=True)
                atexit.register(cls.stop)
            try:
                cls.proc.stdin.write(json.dumps(request) + "\n")
                cls.proc.stdin.flush()
                ready, _, _ = select.select([cls.proc.stdout], [], [], timeout)
                line = cls.proc.stdout.readline() if ready else ""
            except (BrokenPipeError, OSError):
                line = ""
            if line:
                answer = json.loads(line)
                if "error" in answer:
                    raise RuntimeError(f"the judge failed: {answer['error']}")
                return answer
            cls.stop()
            if attempt:
                raise RuntimeError("the judge did not answer" if not ready
                                   else "the judge ended")
        raise AssertionError("unreachable")

    @classmethod
    def submit(cls, request: dict, timeout: float):
        """:meth:`ask` in the background (one request at a time, in order): a future."""
        if cls.pool is None:
            cls.pool = ThreadPoolExecutor(1, thread_name_prefix="p3r-judge")
        return cls.pool.submit(cls.ask, request, timeout)

    @classmethod
    def stop(cls) -> None:
        if cls.proc is not None:
            cls.proc.kill()
            cls.proc.wait()
            cls.proc = None


def _request(assignment: str, notebook: str, cells) -> dict:
    return {"source": str(COURSE / "source" / assignment / f"{notebook}.ipynb"),
               "student": [(label, _plain_python(src)) for label, src in cells],
               "forbidden": policy.FORBIDDEN.get(assignment, []),
               # the folders the OS sandbox hides from the student's process (None: no
               # sandbox here, the kernel has none either)
               "sandbox": (None if sandbox.status() is not None
                           else [str(f) for f in sandbox.hidden_folders()])}


def run_judge(assignment: str, notebook: str, cells, timeout: float = 900) -> dict:
    """The verified points of every test cell of one submission (see :mod:`grading.judge`)."""
    return _Judge.ask(_request(assignment, notebook, cells), timeout)


class _Pending:
    """A judge's answer on its way, for the cells it was asked about."""

    def __init__(self, cells, future):
        self.cells, self.future = cells, future


def submit_judge(assignment: str, notebook: str, cells, timeout: float = 900) -> _Pending:
    """:func:`run_judge` started now, in the background, while the kernel runs the notebook
    (the judge needs only the student's cells, which the kernel does not change)."""
    return _Pending(list(cells), _Judge.submit(_request(assignment, notebook, cells), timeout))


class VerifyGrades(NbGraderPreprocessor):
    """Each test cell's points from :mod:`grading.judge`; the kernel's stdout stays as feedback."""

    def preprocess(self, nb, resources):
        info = resources["nbgrader"]
        assignment, notebook = info["assignment"], info["notebook"]
        cells = student_cells(nb)
        flags = scan.flags(cells)
        pending = resources.pop("p3r_judge", None)
        try:
            if pending is not None and pending.cells == cells:
                result = pending.future.result()
            else:   # not started with the kernel, or the cells are not those it was given
                result = run_judge(assignment, notebook, cells)
            failure = None
        except Exception as e:  # noqa: BLE001 - the judge itself failed: 0 points, say why
            result, failure = {"cells": {}, "notes": []}, f"{type(e).__name__}: {e}"
            self.log.error("%s: grading failed: %s", _who(resources), failure[:500])
        notes = result["notes"]
        scores = {}
        for cell in nb.cells:
            meta = _meta(cell)
            if cell.cell_type != "code" or not meta.get("grade"):
                continue
            verdict = result["cells"].get(meta["grade_id"],
                                          {"points": 0.0, "text": "not graded: "
                                           f"{failure or 'no such test cell in the source'}\n"})
            kept = [o for o in cell.get("outputs", [])
                    if o.get("output_type") == "stream" and o.get("name") == "stdout"]
            text = verdict["text"]
            if notes:
                text += "".join(f"Note: {n}\n" for n in notes)
            cell.outputs = [*kept,
                            NotebookNode(output_type="stream", name="stdout", text=text),
                            NotebookNode(output_type="execute_result", execution_count=None,
                                         metadata={},
                                         data={"text/plain": repr(float(verdict["points"]))})]
            scores[meta["grade_id"]] = verdict["points"]
        entry = {"student": info["student"], "assignment": assignment, "notebook": notebook,
                 "scores": scores, "notes": notes, "flags": flags, "failure": failure,
                 "unsandboxed": sandbox.status(),
                 # the kernel's run and the judge's, from the kernel's start (s)
                 "seconds": round(time.monotonic() - resources.get("p3r_started",
                                                                   time.monotonic()), 2)}
        with open(REPORT, "a", encoding="utf-8") as f:
            f.write(json.dumps(entry) + "\n")
        if flags:
            self.log.warning("%s: held for the instructor (provisional score): %s",
                             _who(resources), "; ".join(flags))
        return nb, resources
