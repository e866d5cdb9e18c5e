"""The instructor's workflow of the P3R course, one command per step (see README.md).

Run it from anywhere; it works on the course folder it lives in::

    python course.py release ["*" | ASSIGNMENT ...]   # nbgrader generate_assignment --force
    python course.py handout DIR [--repo CLONE]       # what students get: releases + a wheel
    python course.py duedate ASSIGNMENT "2027-01-15 17:00:00 UTC"
    python course.py collect ASSIGNMENT               # repair the submissions in submitted/
    python course.py grade ASSIGNMENT [--student ID]  # collect, autograde --force, report
    python course.py grade "*"                        # every assignment, one autograde
    python course.py feedback ASSIGNMENT              # nbgrader generate_feedback --force
    python course.py export [FILE]                    # grades CSV (default grades.csv)

Every nbgrader call runs with this interpreter's ``bin/`` first on ``PATH``
(nbgrader runs ``alembic`` by name). ``grade`` regrades every submission of the
assignment (``--force``), so a resubmission replaces its earlier grade; it exits
0 when the batch finished and prints one line per problem (a repaired
submission, a notebook that could not be graded, a stuck cell, a dead kernel, a
submission held for review), and one line saying that every score is provisional
when the OS sandbox of ``grading/sandbox.py`` could not be used. A mistake in the
command line is one line and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

COURSE = Path(__file__).resolve().parent
REPORT = COURSE / "grading_report.jsonl"


class UsageError(Exception):
    """A mistake in the command line: one line, exit status 2."""


def nbgrader(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """``nbgrader ARGS`` in the course folder, with the environment's bin/ on PATH."""
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    done = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=COURSE, env=env,
                          capture_output=True, text=True, check=False)
    if check and done.returncode != 0:
        sys.stderr.write(done.stdout + done.stderr)
        raise SystemExit(f"nbgrader {' '.join(args)} failed (exit status {done.returncode})")
    return done


def assignments() -> list[str]:
    return sorted(p.name for p in (COURSE / "source").iterdir()
                  if p.is_dir() and any(p.glob("*.ipynb")))


def _assignment(name: str) -> str:
    if name not in assignments():
        raise UsageError(f"no assignment {name!r} in source/ (there are: "
                         f"{', '.join(assignments())})")
    return name


def release(names: list[str]) -> None:
    for name in names or ["*"]:
        nbgrader("generate_assignment", name if name == "*" else _assignment(name), "--force")
    print(f"released to {COURSE / 'release'}")


def _clone(given: Path | None) -> Path:
    """The clone of the repository to build the wheel from (default: p3rlib's own)."""
    if given is None:
        import p3rlib

        given = Path(p3rlib.__file__).resolve().parent.parent
    if not (given / "pyproject.toml").is_file() or not (given / "p3rlib").is_dir():
        raise UsageError(f"{given} is not a clone of the repository (no pyproject.toml and "
                         "p3rlib/ there): give it with --repo")
    return given


def wheel(repo: Path, dest: Path) -> Path:
    """A pure-Python wheel of ``repo/p3rlib`` in ``dest``, built here, offline.

    (pip's own ``pip wheel`` needs setuptools' bdist_wheel, which needs the ``wheel``
    package: not in environment.txt, and not to be downloaded.) The wheel holds the
    package as it is in the clone (without caches) and its metadata from
    pyproject.toml; it installs with ``pip install --no-index --no-deps``.
    """
    import base64
    import hashlib
    import tomllib
    import zipfile

    project = tomllib.loads((repo / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    name, version = project["name"].replace("-", "_"), project["version"]
    info = f"{name}-{version}.dist-info"
    files = {}
    for path in sorted((repo / "p3rlib").rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
            files[path.relative_to(repo).as_posix()] = path.read_bytes()
    requires = "".join(f"Requires-Dist: {r}\n" for r in project.get("dependencies", []))
    files[f"{info}/METADATA"] = (f"Metadata-Version: 2.1\nName: {project['name']}\n"
                                 f"Version: {version}\n"
                                 f"Requires-Python: {project.get('requires-python', '')}\n"
                                 f"{requires}").encode()
    files[f"{info}/WHEEL"] = (b"Wheel-Version: 1.0\nGenerator: p3r-course\n"
                              b"Root-Is-Purelib: true\nTag: py3-none-any\n")
    record = []
    for arc, data in files.items():
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=")
        record.append(f"{arc},sha256={digest.decode()},{len(data)}")
    record.append(f"{info}/RECORD,,")
    files[f"{info}/RECORD"] = ("\n".join(record) + "\n").encode()
    dest.mkdir(parents=True, exist_ok=True)
    out = dest / f"{name}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for arc, data in files.items():
            z.writestr(arc, data)
    return out


def handout(dest: Path, repo: Path | None = None) -> None:
    """The release notebooks and a p3rlib wheel: no source/, no hidden tests, no tests/."""
    if dest.exists() and any(dest.iterdir()):
        raise UsageError(f"{dest} exists and is not empty")
    repo = _clone(repo)
    release([])
    dest.mkdir(parents=True, exist_ok=True)
    for notebook in sorted((COURSE / "release").glob("*/*.ipynb")):
        shutil.copy2(notebook, dest / notebook.name)
    wheels = dest / "wheels"
    wheel(repo, wheels)
    (dest / "README.txt").write_text(
        "The P3R course: open each exercise notebook in JupyterLab.\n"
        "Install the library first (offline, from the wheel of this folder, into an\n"
        "environment that has numpy, scipy and matplotlib):\n\n"
        "    pip install --no-index --no-deps wheels/p3rlib-*.whl\n", encoding="utf-8")
    print(f"hand-out in {dest}: {len(list(dest.glob('*.ipynb')))} notebooks, "
          f"{', '.join(p.name for p in wheels.glob('*.whl'))}")


def duedate(name: str, when: str) -> None:
    nbgrader("db", "assignment", "add", _assignment(name), f"--duedate={when}")
    print(f"{name} is due {when}")


def collect(name: str, students: list[str] | None = None) -> list[str]:
    """Repair the submissions of ``name`` (``"*"``: of every assignment)."""
    sys.path.insert(0, str(COURSE))
    from grading.collect import repair

    problems = []
    for assignment in assignments() if name == "*" else [_assignment(name)]:
        for folder in sorted((COURSE / "submitted").glob(f"*/{assignment}")):
            student = folder.parent.name
            if students and student not in students:
                continue
            notes = repair(COURSE, assignment, student)
            problems += [f"{student}: {note}" if name != "*" else
                         f"{student}/{assignment}: {note}" for note in notes]
    return problems


def grade(name: str, student: str | None) -> int:
    problems = collect(name, [student] if student else None)
    start = REPORT.stat().st_size if REPORT.exists() else 0
    args = ["autograde", name, "--force"] + (["--student", student] if student else [])
    done = nbgrader(*args, check=False)
    log = done.stdout + done.stderr
    for line in log.splitlines():
        if re.search(r"\[AutogradeApp \| (ERROR|CRITICAL)\]", line):
            problems.append(line.split("]", 1)[1].strip())
    entries = []
    if REPORT.exists():
        with open(REPORT, encoding="utf-8") as f:
            f.seek(start)
            entries = [json.loads(line) for line in f if line.strip()]
    for e in entries:
        who = f"{e['student']}/{e['notebook']}"
        problems += [f"{who}: {n}" for n in e["notes"]]
        if e["flags"]:
            problems.append(f"{who}: held for review (provisional score): "
                            + "; ".join(e["flags"]))
        if e["failure"]:
            problems.append(f"{who}: not graded: {e['failure']}")
    for e in entries:
        print(f"{e['student']}: {e['assignment']}: {sum(e['scores'].values()):g} points")
    unsandboxed = sorted({e["unsandboxed"] for e in entries if e.get("unsandboxed")})
    for why in unsandboxed:   # grading.sandbox
        print(f"PROVISIONAL SCORES: {why}, so the students' code could read the course "
              "folder (source/, gradebook.db, other students' files) by an absolute path.")
    print(f"{len(entries)} notebooks graded, {len(problems)} problems"
          + (":" if problems else "."))
    for p in problems:
        print(f"  - {p}")
    return 0


def feedback(name: str) -> None:
    nbgrader("generate_feedback", name if name == "*" else _assignment(name), "--force")
    print(f"feedback in {COURSE / 'feedback'}")


def export(to: str) -> None:
    nbgrader("export", "--to", to)
    print(f"grades in {COURSE / to}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="course.py", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("release").add_argument("assignments", nargs="*")
    p = sub.add_parser("handout")
    p.add_argument("dest", type=Path)
    p.add_argument("--repo", type=Path, help="the clone to build the wheel from")
    p = sub.add_parser("duedate")
    p.add_argument("assignment")
    p.add_argument("when")
    sub.add_parser("collect").add_argument("assignment")
    p = sub.add_parser("grade")
    p.add_argument("assignment")
    p.add_argument("--student")
    sub.add_parser("feedback").add_argument("assignment")
    sub.add_parser("export").add_argument("to", nargs="?", default="grades.csv")
    args = parser.parse_args(argv)
    try:
        if args.command == "release":
            release(args.assignments)
        elif args.command == "handout":
            handout(args.dest, args.repo)
        elif args.command == "duedate":
            duedate(args.assignment, args.when)
        elif args.command == "collect":
            problems = collect(args.assignment)
            print(f"{len(problems)} repairs" + (":" if problems else "."))
            for p in problems:
                print(f"  - {p}")
        elif args.command == "grade":
            return grade(args.assignment, args.student)
        elif args.command == "feedback":
            feedback(args.assignment)
        else:
            export(args.to)
    except UsageError as e:
        print(f"course.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
