"""The instructor's side of grading: expected values that the student's code never sees.

``python -m grading.judge`` (run by :class:`grading.nbgrader_hooks.VerifyGrades`
with the course folder on ``PYTHONPATH``) reads one request as JSON on stdin::

    {"source": path of the source notebook, "student": [(label, source), ...],
     "forbidden": [[module, qualname], ...]}

and writes ``{"cells": {grade_id: {"points": float, "text": str}}, "notes": [...]}``
on stdout. It runs the source notebook's own set-up cells and the hidden blocks of
each of its test cells, exactly as a kernel would run them for the model solution,
but in a namespace where each of the student's functions is a :class:`Remote`: a
call sends the (deep-copied) arguments to a :mod:`grading.runner` process, which
ran the student's cells in a fresh interpreter, and returns the decoded answer.
So the expected values are computed here, in a process that no student code ever
runs in, and a test cell's points are the value its hidden block ends with, not
what a kernel displayed.
"""

from __future__ import annotations

import ast
import contextlib
import functools
import io
import json
import math
import os
import pickle
import re
import select
import struct
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import nbformat

#: how long the student's cells may take to define their functions (s)
SETUP_SECONDS = 30.0
#: how long one call of a student's function may take at most (the hidden cells'
#: own per-case limits, 2 to 5 s, are shorter and stop a case first)
CALL_SECONDS = 60.0

RUNNER = (Path(__file__).parent / "runner.py").read_text(encoding="utf-8")
HIDDEN = re.compile(r"### BEGIN HIDDEN TESTS\n(.*?)### END HIDDEN TESTS", re.S)


class RunnerGone(Exception):
    """The student's process ended (os._exit, a crash, memory) or did not answer."""


def source_parts(path):
    """(set-up cells, {grade_id: (points, hidden code)}, names the answers define)."""
    nb = nbformat.read(path, 4)
    setup, tests, names = [], {}, []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade"):
            tests[meta["grade_id"]] = (float(meta["points"]),
                                       "\n".join(HIDDEN.findall(cell.source)))
        elif meta.get("solution"):
            for node in ast.parse(cell.source).body:
                if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                    names.append(node.name)
        elif meta.get("grade_id") != "install_p3rlib":
            setup.append(cell.source)
    return setup, tests, names


class _Pickler(pickle.Pickler):
    """Pickles for the runner; the judge's functions among the arguments (the closure
    and network of ex09) stay here and are called back (``("callback", id)``)."""

    def __init__(self, file, callbacks: dict):
        super().__init__(file)
        self.callbacks = callbacks

    def persistent_id(self, obj):
        if isinstance(obj, (types.FunctionType, types.MethodType, functools.partial)):
            self.callbacks[id(obj)] = obj
            return ("callback", id(obj))
        return None


def _frame(obj, callbacks: dict | None = None) -> bytes:
    buffer = io.BytesIO()
    _Pickler(buffer, {} if callbacks is None else callbacks).dump(obj)
    data = buffer.getvalue()
    return struct.pack("<Q", len(data)) + data


class Runner:
    """One :mod:`grading.runner` process; started again after a time-out or a death."""

    def __init__(self, request: dict, notes: list[str]):
        self.request, self.notes = request, notes
        self.proc = None
        self.defined: dict[str, str] = {}
        self.skip: list[int] = []
        self.busy = False

    def _env(self) -> dict:
        keep = ("PATH", "LANG", "LC_ALL", "PYTHONPATH", "OPENBLAS_NUM_THREADS",
                "OMP_NUM_THREADS", "MKL_NUM_THREADS", "SYSTEMROOT", "VIRTUAL_ENV")
        env = {k: v for k, v in os.environ.items() if k in keep}
        course = str(Path(__file__).resolve().parent.parent)
        if "PYTHONPATH" in env:  # the course's own folder is for the judge only
            env["PYTHONPATH"] = os.pathsep.join(
                p for p in env["PYTHONPATH"].split(os.pathsep)
                if p and Path(p).resolve() != Path(course))
        env["MPLBACKEND"] = "Agg"
        env["HOME"] = self.tmp
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        return env

    def _recv(self, seconds: float):
        deadline = time.monotonic() + seconds
        head = b""
        out = self.proc.stdout
        while True:
            need = 8 - len(head) if len(head) < 8 else 8 + struct.unpack("<Q", head[:8])[0] \
                - len(head)
            if len(head) >= 8 and need == 0:
                return json.loads(head[8:].decode())
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            ready, _, _ = select.select([out], [], [], left)
            if not ready:
                raise TimeoutError
            chunk = os.read(out.fileno(), min(need, 1 << 20))
            if not chunk:
                raise RunnerGone("the grading process of your code ended")
            head += chunk

    def launch(self) -> None:
        """Start the process; :meth:`start` waits for it to have run the cells."""
        self.tmp = tempfile.mkdtemp(prefix="p3r-grading-")
        command = [sys.executable, "-c", RUNNER]
        if self.request.get("sandbox") is not None:   # see grading.sandbox
            from grading.sandbox import wrap

            command = wrap(command, [Path(f) for f in self.request["sandbox"]])
        self.proc = subprocess.Popen(command, cwd=self.tmp,
                                     env=self._env(), stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        setup = {k: v for k, v in self.request.items() if k != "sandbox"}
        self.proc.stdin.write(_frame({**setup, "skip": self.skip}))
        self.proc.stdin.flush()

    def start(self) -> None:
        """Start the process (unless launched), run the cells; a statement that never
        ends is skipped."""
        for _attempt in range(4):
            if self.proc is None:
                self.launch()
            current = None
            try:
                while True:
                    msg = self._recv(SETUP_SECONDS)
                    if "ready" in msg:
                        self.defined = msg["ready"]
                        self.busy = False
                        return
                    current = msg
            except (TimeoutError, RunnerGone, ValueError) as e:
                self.stop()
                if current is None or isinstance(e, ValueError):
                    break
                self.skip.append(current["statement"])
                self.notes.append(f"line {current['line']} of {current['file']} did not "
                                  f"finish within {SETUP_SECONDS:g} s (or ended the "
                                  "process): it was skipped when grading")
        self.defined = {}
        self.notes.append("your cells could not be run for grading")

    def stop(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.proc = None

    def call(self, name: str, args: tuple):
        if self.proc is None or self.busy:
            self.stop()
            self.start()
        if self.proc is None:
            raise RunnerGone("your cells could not be run for grading")
        self.busy = True
        callbacks: dict = {}
        self._send(_frame((name, args), callbacks))
        while True:
            try:
                answer = self._recv(CALL_SECONDS)
            except RunnerGone:
                self.stop()
                raise RunnerGone("your function ended the process that ran it (os._exit? "
                                 "a crash? too much memory?)") from None
            except TimeoutError:
                self.stop()
                raise
            if "callback" not in answer:
                break
            fn = callbacks.get(answer["callback"])
            try:
                reply = ("return", fn(*[decode(a) for a in answer["args"]]))
            except Exception as e:  # noqa: BLE001 - the student called it with bad arguments
                reply = ("raise", f"{type(e).__name__}: {e}")
            self._send(_frame(reply, callbacks))
        self.busy = False
        return answer

    def _send(self, data: bytes) -> None:
        try:
            self.proc.stdin.write(data)
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            self.stop()
            raise RunnerGone("the grading process of your code ended") from None


class Opaque:
    """A value that the student's function returned and that cannot be sent as data."""

    def __init__(self, type_name: str, shown: str):
        self.type_name, self.shown = type_name, shown

    def __repr__(self) -> str:
        return f"<{self.type_name} object>"


def decode(x):
    """The value :func:`grading.runner.encode` wrote, rebuilt from plain types."""
    import numpy as np

    if not isinstance(x, dict):
        return x
    t = x["t"]
    if t == "int":
        return int(x["v"])
    if t == "float":
        return float(x["v"])
    if t == "complex":
        return complex(float(x["re"]), float(x["im"]))
    if t == "npscalar":
        v = float(x["v"]) if isinstance(x["v"], str) else x["v"]
        return np.dtype(x["dtype"]).type(v)
    if t == "nd":
        dtype = np.dtype(x["dtype"])
        data = [float(v) for v in x["data"]] if dtype.kind == "f" else x["data"]
        return np.array(data, dtype=dtype).reshape(x["shape"])
    if t == "ndc":
        re_ = np.array([float(v) for v in x["re"]])
        im = np.array([float(v) for v in x["im"]])
        return (re_ + 1j * im).reshape(x["shape"])
    if t == "ndobj":
        out = np.empty(len(x["items"]), dtype=object)
        for i, v in enumerate(x["items"]):
            out[i] = decode(v)
        return out.reshape(x["shape"])
    if t == "list":
        return [decode(v) for v in x["items"]]
    if t == "tuple":
        return tuple(decode(v) for v in x["items"])
    if t == "dict":
        items = [(decode(k), decode(v)) for k, v in x["items"]]
        try:
            return dict(items)
        except TypeError:
            return Opaque("dict", "a dict with unhashable keys")
    return Opaque(str(x.get("type", "object")), str(x.get("repr", "")))


def _exception(info: dict) -> BaseException:
    """An exception like the one the student's code raised (its class where it is known)."""
    import builtins
    import importlib

    cls = None
    if info["module"] == "builtins":
        cls = getattr(builtins, info["type"], None)
    elif info["module"].startswith(("p3rlib.", "numpy")):
        with contextlib.suppress(Exception):
            cls = getattr(importlib.import_module(info["module"]), info["type"], None)
    if not (isinstance(cls, type) and issubclass(cls, BaseException)):
        cls = type(info["type"], (Exception,), {})
    try:
        return cls(info["message"])
    except Exception:  # noqa: BLE001 - a class whose constructor wants other arguments
        return type(info["type"], (Exception,), {})(info["message"])


class Remote:
    """The student's function ``name``, as the hidden cells call it."""

    def __init__(self, runner: Runner, name: str):
        self.runner, self.__name__ = runner, name

    def __call__(self, *args):
        answer = self.runner.call(self.__name__, args)
        if "raised" in answer:
            raise _exception(answer["raised"])
        return decode(answer["ok"])

    def __repr__(self) -> str:
        return f"<your function {self.__name__}>"


def _top_level_names(statements) -> set[str]:
    """The names that ``statements`` use when they run (not inside defs, lambdas, classes)."""
    used: set[str] = set()

    def visit(node):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            for default in getattr(getattr(node, "args", None), "defaults", []):
                visit(default)
            return
        if isinstance(node, ast.Name):
            used.add(node.id)
        for child in ast.iter_child_nodes(node):
            visit(child)

    for statement in statements:
        visit(statement)
    return used


class Source:
    """One source notebook, run once per judge process: its set-up cells, and the part
    of each hidden block before its last expression (the expected values), when that
    part does not call the student's functions. Each submission then only binds its
    functions and evaluates the last expressions (the ``checking.graded`` calls)."""

    def __init__(self, path: str):
        self.setup, self.tests, self.names = source_parts(path)
        self.namespace: dict = {"__name__": "__main__"}
        sink = io.StringIO()
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            for source in self.setup:
                exec(compile(source, "<set-up>", "exec"), self.namespace)
        self.parts = {}
        self.ready = True   # the prefixes ran: only the last expressions are left
        for grade_id, (points, code) in self.tests.items():
            tree = ast.parse(code)
            last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) \
                else None
            self.parts[grade_id] = (points, tree, last)
            if _top_level_names(tree.body) & set(self.names):
                self.ready = False
        # each prefix runs in a namespace of its own, a copy of the one before, so that a
        # later cell's `_cases` (say) does not replace an earlier one's
        self.spaces = {grade_id: self.namespace for grade_id in self.parts}
        if self.ready:
            space = self.namespace
            for name in self.names:   # a prefix may only define what uses them
                space[name] = None
            with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
                for grade_id, (_, tree, _) in self.parts.items():
                    space = dict(space)
                    exec(compile(tree, "<hidden tests>", "exec"), space)
                    self.spaces[grade_id] = space

    def bind(self, name: str, value) -> None:
        """``name`` is ``value`` in every namespace (functions look it up in theirs)."""
        for space in [self.namespace, *self.spaces.values()]:
            space[name] = value

    def grade(self, grade_id: str):
        """The value of the hidden block of ``grade_id`` (what a kernel would show)."""
        _, tree, last = self.parts[grade_id]
        space = self.spaces[grade_id]
        if not self.ready:
            exec(compile(tree, "<hidden tests>", "exec"), space)
        if last is None:
            return None
        return eval(compile(ast.Expression(last.value), "<hidden tests>", "eval"), space)


_SOURCES: dict[str, Source] = {}


def _constants() -> dict:
    from p3rlib.teaching import exercises

    return {"exercises": {k: v for k, v in vars(exercises).items()
                          if k.isupper() and isinstance(v, (tuple, str, int, float))}}


def judge(request: dict) -> dict:
    notes: list[str] = []
    path = request["source"]
    setup, _, names = source_parts(path)
    runner = Runner({"setup": setup, "student": request["student"], "names": names,
                     "forbidden": request.get("forbidden", []), "constants": _constants(),
                     "sandbox": request.get("sandbox")},
                    notes)
    runner.launch()  # it runs the cells while the source is prepared here
    if path not in _SOURCES:
        _SOURCES[path] = Source(path)
    source = _SOURCES[path]
    runner.start()
    for name in source.names:
        source.bind(name, Remote(runner, name))
    cells = {}
    for grade_id, (points, _, _) in source.parts.items():
        out = io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
                value = source.grade(grade_id)
            earned = float(value)
            if not math.isfinite(earned):
                raise ValueError(f"the hidden tests ended with {value!r}")
        except Exception as e:  # noqa: BLE001 - the grading itself failed: 0 and say why
            earned = 0.0
            out.write(f"grading stopped: {type(e).__name__}: {e}\n")
        # the checker names the innermost frame of a failure: Remote's, for the student's
        # exception; the student's own line is in the message already
        text = re.sub(r" \(line \d+: raise _exception\(answer\[\"raised\"\]\)\)", "",
                      out.getvalue())
        cells[grade_id] = {"points": min(max(earned, 0.0), points), "text": text}
    runner.stop()
    return {"cells": cells, "notes": notes}


def serve() -> None:
    """Answer one JSON request per line of stdin with one JSON line (the course's
    preprocessor keeps one judge for a whole ``nbgrader autograde``)."""
    channel = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)   # anything else written to stdout goes to stderr
    for line in sys.stdin:
        if not line.strip():
            continue
        try:
            result = judge(json.loads(line))
        except Exception as e:  # noqa: BLE001 - reported to the preprocessor, which says so
            result = {"error": f"{type(e).__name__}: {e}"}
        channel.write(json.dumps(result) + "\n")
        channel.flush()


def main() -> None:
    if sys.argv[1:] == ["--serve"]:
        serve()
        return
    request = json.loads(sys.stdin.read())
    result = judge(request)
    sys.stdout.write(json.dumps(result))


if __name__ == "__main__":
    main()
