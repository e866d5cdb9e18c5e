"""The operating-system sandbox of the processes that run a student's code while grading.

Two processes run a submission's code: its kernel (:class:`grading.nbgrader_hooks.
RobustExecute`) and the judge's student process (:mod:`grading.runner`). Where Linux
lets an ordinary user make namespaces, each of them is started by :func:`wrap`::

    unshare --user --map-root-user --mount --pid --fork --kill-child --mount-proc
        sh -c SCRIPT  UID GID  FOLDER ... --  COMMAND ...

In its own user, mount and PID namespaces the script mounts an empty read-only
``tmpfs`` over each folder of :func:`hidden_folders` (the course folder, with
``source/``, the gradebook, ``submitted/``, ``autograded/`` and ``feedback/``; and the
repository's ``notebooks/course`` and ``tests`` when p3rlib is imported from a clone),
then runs the command in a second user namespace as an ordinary user (no
capabilities): it cannot unmount the empty folders (they belong to the namespace
above), and its ``/proc`` shows only its own processes, so the grader's working
folder cannot be reached through ``/proc/<pid>/cwd`` either. The kernel's private
folder and the judge's empty folder are in the temporary folder, which stays as it
is; so does the rest of the disk.

:func:`status` says at run time whether the sandbox works here (it runs it once on a
folder of its own and checks that the folder is hidden); ``P3R_COURSE_SANDBOX=off``
turns it off. Without it, grading goes on and ``course.py grade`` says that the
scores are provisional, and why.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

COURSE = Path(__file__).resolve().parent.parent
#: ``P3R_COURSE_SANDBOX=off`` grades without the sandbox (the scores are provisional)
SWITCH = "P3R_COURSE_SANDBOX"
#: the namespaces: user (root inside, to mount), mount, PID with its own /proc
UNSHARE = ["--user", "--map-root-user", "--mount", "--pid", "--fork", "--kill-child",
           "--mount-proc"]
#: mounts the empty folders, then runs the command as an ordinary user of a nested user
#: namespace (sh stays PID 1 of the namespace, so the command is an ordinary process:
#: the signals it sends itself, a kernel's os.kill(os.getpid(), 9), work as usual).
#: ipykernel's parent poller would take sh, PID 1, for init and stop the kernel at
#: once, so JPY_PARENT_PID goes (the kernel manager still stops the kernel)
SCRIPT = ('uid=$1 gid=$2; shift 2\n'
          'unset JPY_PARENT_PID\n'
          'while [ "$1" != -- ]; do\n'
          '  mount -t tmpfs -o ro,nosuid,nodev,size=4k,mode=0555 p3r-hidden "$1" || exit 125\n'
          '  shift\n'
          'done\n'
          'shift\n'
          'unshare --user --map-user="$uid" --map-group="$gid" -- "$@"\n')


def hidden_folders() -> list[Path]:
    """The folders the sandbox empties: the course and, when p3rlib comes from a clone
    of the repository, that clone's course and test suite (both hold the solutions)."""
    folders = [COURSE]
    spec = importlib.util.find_spec("p3rlib")
    if spec is not None and spec.origin:
        clone = Path(spec.origin).resolve().parent.parent
        if (clone / "pyproject.toml").is_file():
            folders += [clone / "notebooks" / "course", clone / "tests"]
    needed = [Path(sys.prefix).resolve(), Path(sys.executable).resolve(),
              Path(tempfile.gettempdir()).resolve(), Path(spec.origin).resolve()
              if spec is not None and spec.origin else COURSE / "-"]
    kept = []
    for folder in (f.resolve() for f in folders):
        if folder.is_dir() and folder not in kept and not any(
                n == folder or folder in n.parents for n in needed):
            kept.append(folder)
    return kept


def _ids() -> tuple[int, int]:
    """The ordinary user inside: the grader's own ids (nobody's when the grader is root)."""
    uid, gid = os.getuid(), os.getgid()
    return (uid, gid) if uid else (65534, 65534)


def wrap(command: list[str], folders: list[Path] | None = None) -> list[str]:
    """``command`` run in the sandbox, with ``folders`` (default :func:`hidden_folders`)
    hidden. Use it only where :func:`status` says the sandbox works."""
    folders = hidden_folders() if folders is None else folders
    uid, gid = _ids()
    return [shutil.which("unshare") or "unshare", *UNSHARE, "--", "sh", "-c", SCRIPT,
            "p3r-sandbox", str(uid), str(gid), *map(str, folders), "--", *command]


@functools.cache
def status() -> str | None:
    """``None`` when the sandbox works here, or why it does not (one line)."""
    if os.environ.get(SWITCH, "").lower() in ("0", "off", "no", "false"):
        return f"the OS sandbox is turned off ({SWITCH}={os.environ[SWITCH]})"
    if not sys.platform.startswith("linux"):
        return f"the OS sandbox needs Linux namespaces (this is {sys.platform})"
    if shutil.which("unshare") is None:
        return "the OS sandbox needs util-linux's unshare, which is not on PATH"
    with tempfile.TemporaryDirectory(prefix="p3r-sandbox-probe-") as tmp:
        secret = Path(tmp) / "hidden"
        secret.mkdir()
        (secret / "marker").write_text("visible")
        probe = ("import os, sys; sys.exit(0 if not os.listdir(sys.argv[1]) "
                 "and os.getuid() != 0 else 3)")
        try:
            done = subprocess.run(wrap([sys.executable, "-c", probe, str(secret)], [secret]),
                                  capture_output=True, text=True, timeout=60, check=False)
        except (OSError, subprocess.SubprocessError) as e:
            return f"the OS sandbox could not be started ({type(e).__name__}: {e})"
    if done.returncode == 0:
        return None
    why = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
    return f"this machine does not allow the OS sandbox (unshare: {why[:200]})"
