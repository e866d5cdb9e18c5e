"""The student's side of grading: a fresh interpreter that runs the submission's cells.

The judge (:mod:`grading.judge`) starts this file's code with ``python -c`` in an
empty temporary folder, with a scrubbed environment, so nothing of the course
(its path, source/, the gradebook, the hidden tests or their expected values)
is handed to it. It talks to the judge over its original stdin and stdout,
which it moves to private descriptors before any student code runs (fd 0, 1
and 2 then point at /dev/null, so the student's prints and warnings go
nowhere).

Messages are length-prefixed frames: the judge sends pickles (trusted data),
this process answers in JSON only (the judge never unpickles anything that
student code could have written). The first message sets the run up:

``{"setup": [source, ...], "student": [(label, source), ...],
"names": [...], "forbidden": [[module, qualname], ...], "constants": {...},
"skip": [index, ...]}``

The set-up cells (the course's own, read from source/) run first, then every
top-level definition, import and assignment of the student's cells, one
statement at a time (loops, bare expressions and calls at the top level are
exploration, not answers, and are not run). Before the student's statements
run, ``p3rlib.teaching`` is replaced by a stand-in that holds only the
constants the exercises hand out, and each routine that the notebook's library
policy forbids is replaced, wherever p3rlib binds it, by a guard that raises
:class:`ForbiddenCall` unless p3rlib's own code calls it (library code calling it
still works; the student's cells, the set-up cells' functions and code compiled
at run time under any name may not). Before each statement the runner reports its index, so that the
judge can skip one that never ends and start again.

Then each message ``(name, args)`` calls the student's ``name(*args)`` and the
answer is ``{"ok": encoded value}`` or ``{"raised": {...}}``.
"""

import ast
import json
import os
import pickle
import struct
import sys
import traceback
import types

LIMIT = 64 * 1024 * 1024  # bytes of one answer; a larger return value is "too large"


def _channels():
    """The protocol's private descriptors; fd 0, 1 and 2 are sent to /dev/null."""
    rd, wr = os.dup(0), os.dup(1)
    null = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(null, fd)
    return os.fdopen(rd, "rb", buffering=0), os.fdopen(wr, "wb", buffering=0)


class _Unpickler(pickle.Unpickler):
    """Pickles of the judge; a function of the judge's (``("callback", id)``) becomes a
    stand-in that asks the judge to call it (see :func:`_callback`)."""

    def persistent_load(self, pid):
        if isinstance(pid, tuple) and pid[0] == "callback":
            return _callback(pid[1])
        raise pickle.UnpicklingError("unknown persistent id")


#: the protocol's descriptors (set by main)
_CHANNEL = {}


def _callback(ident):
    def call_the_judge(*args):
        _write(_CHANNEL["wr"], {"callback": ident, "args": [encode(a) for a in args]})
        kind, value = _read(_CHANNEL["rd"])
        if kind == "return":
            return value
        raise RuntimeError(value)
    call_the_judge.__name__ = "function"
    return call_the_judge


def _read(stream):
    head = b""
    while len(head) < 8:
        chunk = stream.read(8 - len(head))
        if not chunk:
            raise EOFError
        head += chunk
    (size,) = struct.unpack("<Q", head)
    data = bytearray()
    while len(data) < size:
        chunk = stream.read(min(size - len(data), 1 << 20))
        if not chunk:
            raise EOFError
        data += chunk
    import io

    return _Unpickler(io.BytesIO(bytes(data))).load()


def _write(stream, obj):
    try:
        data = json.dumps(obj, allow_nan=True).encode()
    except (TypeError, ValueError, RecursionError) as e:
        data = json.dumps({"raised": {"type": "TypeError", "module": "builtins",
                                      "message": f"the answer cannot be sent back: {e}"}}
                          ).encode()
    if len(data) > LIMIT:
        data = json.dumps({"ok": {"t": "opaque", "type": "too large",
                                  "repr": f"an answer of {len(data)} bytes"}}).encode()
    stream.write(struct.pack("<Q", len(data)) + data)


def encode(x, depth=0):
    """``x`` as plain JSON data (see judge.decode); anything else becomes "opaque"."""
    import numpy as np

    if depth > 20:
        return {"t": "opaque", "type": "deep", "repr": "a value nested too deeply"}
    if x is None or type(x) in (bool, str):
        return x
    if type(x) is int:
        return {"t": "int", "v": str(x)} if abs(x) > 2**53 else x
    if type(x) is float:
        return {"t": "float", "v": repr(x)}
    if type(x) is complex:
        return {"t": "complex", "re": repr(x.real), "im": repr(x.imag)}
    if isinstance(x, np.generic) and type(x).__module__ == "numpy":
        if x.dtype.kind in "biuf":
            return {"t": "npscalar", "dtype": x.dtype.str,
                    "v": repr(x.item()) if x.dtype.kind == "f" else x.item()}
    if type(x) is np.ndarray or (isinstance(x, np.ndarray) and type(x).__module__ == "numpy"):
        arr = np.asarray(x)
        if arr.size > 10**7:
            return {"t": "opaque", "type": "ndarray", "repr": f"an array of shape {arr.shape}"}
        if arr.dtype.kind in "biuf":
            flat = [repr(v) for v in arr.astype(float).ravel().tolist()] \
                if arr.dtype.kind == "f" else arr.ravel().tolist()
            return {"t": "nd", "dtype": arr.dtype.str, "shape": list(arr.shape), "data": flat}
        if arr.dtype.kind == "c":
            return {"t": "ndc", "shape": list(arr.shape),
                    "re": [repr(v) for v in arr.real.ravel().tolist()],
                    "im": [repr(v) for v in arr.imag.ravel().tolist()]}
        if arr.dtype.kind in "OUS" and arr.size <= 10**5:
            return {"t": "ndobj", "shape": list(arr.shape),
                    "items": [encode(v, depth + 1) for v in arr.ravel().tolist()]}
    if type(x) in (list, tuple) and len(x) <= 10**6:
        return {"t": type(x).__name__, "items": [encode(v, depth + 1) for v in x]}
    if type(x) is dict and len(x) <= 10**5:
        return {"t": "dict", "items": [[encode(k, depth + 1), encode(v, depth + 1)]
                                       for k, v in x.items()]}
    try:
        shown = object.__repr__(x)
    except BaseException:  # noqa: BLE001
        shown = "?"
    return {"t": "opaque", "type": type(x).__name__ if isinstance(type(x).__name__, str)
            else "object", "repr": shown[:200]}


def _raised(e, student_files):
    """What the judge needs of an exception of the student's code."""
    where = ""
    try:
        frames = [f for f in traceback.extract_tb(e.__traceback__)
                  if f.filename in student_files]
        if frames:
            f = frames[-1]
            code = student_files[f.filename].split("\n")[f.lineno - 1].strip()[:160]
            where = f" (line {f.lineno} of {f.filename.strip('<>')}: {code})"
    except BaseException:  # noqa: BLE001 - a doctored traceback must not matter
        where = ""
    try:
        message = str(e)[:300]
    except BaseException:  # noqa: BLE001
        message = "?"
    cls = type(e)
    return {"raised": {"type": cls.__name__, "module": cls.__module__,
                       "message": message + where}}


class ForbiddenCall(Exception):
    """Student code called a routine that the notebook's library policy forbids."""


def _library_caller(frame) -> bool:
    """Is ``frame`` code of p3rlib itself? (its function lives in a module of p3rlib, and
    was compiled from that module's file): only then may it call a forbidden routine.
    Code of the student's cells, of the set-up cells, code compiled at run time under
    another name and any other caller may not."""
    space = frame.f_globals
    name = space.get("__name__")
    module = sys.modules.get(name) if isinstance(name, str) else None
    return (isinstance(name, str) and (name == "p3rlib" or name.startswith("p3rlib."))
            and module is not None and getattr(module, "__dict__", None) is space
            and frame.f_code.co_filename == getattr(module, "__file__", None))


def _forbid(forbidden, student_files, namespace):
    """Guard each forbidden ``(module, qualname)`` wherever p3rlib or ``namespace`` binds it."""
    import importlib

    for module_name, qualname in forbidden:
        try:
            owner = importlib.import_module(module_name)
            *path, attr = qualname.split(".")
            for part in path:
                owner = getattr(owner, part)
            if isinstance(owner, type):
                original = next(k.__dict__[attr] for k in owner.__mro__ if attr in k.__dict__)
            else:
                original = getattr(owner, attr)
        except (ImportError, AttributeError, StopIteration):
            continue
        text = (f"{module_name}.{qualname} may not be used in this exercise (see the "
                "notebook's library policy)")

        def guarded(fn, text=text):
            def guard(*args, **kwargs):
                if not _library_caller(sys._getframe(1)):
                    raise ForbiddenCall(text)
                return fn(*args, **kwargs)
            guard.__name__ = getattr(fn, "__name__", "guard")
            guard.__doc__ = getattr(fn, "__doc__", None)
            return guard

        if isinstance(original, property):
            replacement = property(guarded(original.fget), original.fset, original.fdel)
        elif isinstance(original, (staticmethod, classmethod)):
            replacement = type(original)(guarded(original.__func__))
        else:
            replacement = guarded(original)
        if isinstance(owner, type):
            setattr(owner, attr, replacement)
            continue
        for mod in list(sys.modules.values()):
            if getattr(mod, "__name__", "").startswith("p3rlib"):
                for key, value in list(vars(mod).items()):
                    if value is original:
                        setattr(mod, key, replacement)
        for key, value in list(namespace.items()):  # what the set-up cells imported
            if value is original:
                namespace[key] = replacement


def _stand_in_teaching(constants):
    """``p3rlib.teaching`` and its modules as stand-ins that hold only ``constants``."""
    def unavailable(name):
        def stub(*args, **kwargs):
            raise ForbiddenCall(f"p3rlib.teaching.{name} is not available while grading")
        return stub

    for key in [k for k in sys.modules if k == "p3rlib.teaching"
                or k.startswith("p3rlib.teaching.")]:
        del sys.modules[key]
    package = types.ModuleType("p3rlib.teaching")
    package.__path__ = []
    for sub in ("exercises", "checking"):
        module = types.ModuleType(f"p3rlib.teaching.{sub}")
        for name, value in constants.get(sub, {}).items():
            setattr(module, name, value)
        module.__getattr__ = (lambda attr, sub=sub: unavailable(f"{sub}.{attr}"))
        sys.modules[module.__name__] = module
        setattr(package, sub, module)
    sys.modules["p3rlib.teaching"] = package
    import p3rlib

    p3rlib.teaching = package


#: top-level statements of a student's cell that are run: definitions and bindings
RUN = (ast.Import, ast.ImportFrom, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef,
       ast.Assign, ast.AnnAssign, ast.AugAssign)


def main():
    rd, wr = _channels()
    _CHANNEL.update(rd=rd, wr=wr)
    setup = _read(rd)
    namespace = {"__name__": "__main__", "__builtins__": __builtins__}
    student_files = {}
    _stand_in_teaching(setup["constants"])
    for i, source in enumerate(setup["setup"]):
        try:
            exec(compile(source, f"<set-up cell {i + 1}>", "exec"), namespace)
        except BaseException:  # noqa: BLE001, S110 - a set-up cell may print or plot
            pass
    statements = []
    for label, source in setup["student"]:
        filename = f"<{label}>"
        student_files[filename] = source
        try:
            tree = ast.parse(source, filename)
        except SyntaxError:
            continue
        for node in tree.body:
            if isinstance(node, RUN):
                statements.append((filename, node))
    _forbid(setup["forbidden"], student_files, namespace)
    skip = set(setup["skip"])
    for i, (filename, node) in enumerate(statements):
        if i in skip:
            continue
        _write(wr, {"statement": i, "line": node.lineno, "file": filename.strip("<>")})
        try:
            exec(compile(ast.Module([node], []), filename, "exec"), namespace)
        except BaseException:  # noqa: BLE001, S110 - a failing statement leaves its name unset
            pass
    defined = {name: ("callable" if callable(namespace[name]) else "value")
               for name in setup["names"] if name in namespace}
    _write(wr, {"ready": defined})
    while True:
        try:
            name, args = _read(rd)
        except EOFError:
            return
        fn = namespace.get(name)
        try:
            if fn is None:
                raise NameError(f"name {name!r} is not defined in your notebook")
            answer = {"ok": encode(fn(*args))}
        except BaseException as e:  # noqa: BLE001 - every student mistake goes back as text
            answer = _raised(e, student_files)
        _write(wr, answer)


if __name__ == "__main__":
    main()
