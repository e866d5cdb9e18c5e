"""The environment a submission's kernel gets while autograding (notebooks/course/grading).

``RobustExecute`` runs each kernel in a private copy of the submission's folder, with
an environment from which the course folder's path is gone; ``tests/teaching/test_course.py``
grades a submission that looks for the course by relative paths. Here: the rule for the
environment itself, on made-up values.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

COURSE = Path(__file__).resolve().parents[2] / "notebooks" / "course"

pytestmark = [pytest.mark.course,
              pytest.mark.skipif(shutil.which("nbgrader", path=os.path.dirname(sys.executable))
                                 is None, reason="nbgrader is not installed (environment.txt)")]


@pytest.fixture(scope="module")
def hooks():
    sys.path.insert(0, str(COURSE))
    try:
        from grading import nbgrader_hooks
    finally:
        sys.path.remove(str(COURSE))
    return nbgrader_hooks


def test_the_kernel_environment_names_no_course_folder(hooks):
    course = str(hooks.COURSE)
    environ = {"PATH": "/usr/bin", "HOME": "/home/teacher", "PWD": course,
               "OLDPWD": "/home/teacher", "COURSE_DIR": course + "/source",
               "OPENBLAS_NUM_THREADS": "1"}
    env = hooks._kernel_env(environ, "/tmp/p3r-kernel-x/submission")
    assert env == {"PATH": "/usr/bin", "HOME": "/home/teacher",
                   "PWD": "/tmp/p3r-kernel-x/submission", "OPENBLAS_NUM_THREADS": "1"}
    assert not any(course in v for v in env.values())
    assert environ["PWD"] == course   # the grader's own environment is left as it was


@pytest.fixture
def sandbox():
    sys.path.insert(0, str(COURSE))
    try:
        from grading import sandbox
    finally:
        sys.path.remove(str(COURSE))
    sandbox.status.cache_clear()
    yield sandbox
    sandbox.status.cache_clear()


def test_the_sandbox_can_be_turned_off(sandbox, monkeypatch):
    monkeypatch.setenv(sandbox.SWITCH, "off")
    assert sandbox.status() == f"the OS sandbox is turned off ({sandbox.SWITCH}=off)"


def test_a_machine_without_namespaces_is_named_in_one_line(sandbox, monkeypatch, tmp_path):
    """An ``unshare`` that fails (as in a container without unprivileged user namespaces),
    and none at all: grading goes on, and the status says why there is no sandbox."""
    monkeypatch.delenv(sandbox.SWITCH, raising=False)
    fake = tmp_path / "unshare"
    fake.write_text("#!/bin/sh\necho 'unshare: unshare failed: Operation not permitted' >&2\n"
                    "exit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ.get('PATH', '')}")
    if not sys.platform.startswith("linux"):
        pytest.skip("the sandbox is for Linux only")
    assert sandbox.status() == ("this machine does not allow the OS sandbox (unshare: unshare: "
                                "unshare failed: Operation not permitted)")
    sandbox.status.cache_clear()
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    assert sandbox.status() == "the OS sandbox needs util-linux's unshare, which is not on PATH"


def test_the_sandbox_hides_the_course_here_when_the_machine_allows_it(sandbox):
    """Where the namespaces work, a process in the sandbox finds the hidden folders empty
    (and runs as an ordinary user); this is the probe that grading itself runs."""
    why = sandbox.status()
    if why is not None:
        pytest.skip(why)
    probe = ("import os, sys; print(sorted(len(os.listdir(f)) for f in sys.argv[1:]), "
             "os.getuid() != 0)")
    folders = sandbox.hidden_folders()
    done = subprocess.run(sandbox.wrap([sys.executable, "-c", probe, *map(str, folders)]),
                          capture_output=True, text=True, timeout=60, check=True)
    assert done.stdout.strip() == f"{[0] * len(folders)} True", done.stdout
    assert all(any(f.iterdir()) for f in folders)   # outside the sandbox they are full
