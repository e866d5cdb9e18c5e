"""The one way p3rlib writes files: staged, checked first, all or nothing.

Every file that the library or ``python -m p3rlib`` writes (a run's CSV,
:meth:`p3rlib.studies.SweepResult.save`, the nine files of ``reproduce``) goes
through :class:`OutputFiles` (or :func:`write_file`, its one-file form). It
imports nothing of p3rlib, so every layer may use it (the import contracts in
``pyproject.toml`` keep it at the bottom). The rules:

* **Checked before any work.** Every target is checked when the ``with`` block
  is entered, before anything is computed: an empty placeholder for each file
  is created in a staging folder on the target's own file system, which proves
  that the folder can be written and the name is valid there.
* **Staged next to the real target.** The staging folder is a hidden
  ``.<name>.p3rlib-tmp-<pid>-<random>`` folder inside the folder that really
  holds the target (symlinks resolved), so the final ``rename`` never crosses a
  file system (mount points, Docker bind mounts, symlinks to another disk).
  When the target's folder does not exist yet, the staging folder goes into the
  nearest existing ancestor, and the missing folders are created only when the
  files are moved into place.
* **All or nothing.** Files are moved into place only when the ``with`` block
  ends without an exception. The move is a ``rename`` per file; the old file of
  each target is kept (hard link, or rename) until every rename has succeeded,
  and put back if one fails, so a failure leaves the old files untouched.
  SIGINT and SIGTERM are held off during the renames.
* **Regular files only.** An existing regular file is replaced atomically and
  keeps its permission bits (and owner, when allowed); hard links to the old
  file keep the old content. A symlink is followed and the file it points to
  is replaced (the link stays a link), as ``cp`` and the shell's ``>`` write
  through a link. Refused with a one-line error, like ``cp`` refuses a dangling
  link: a folder, a dangling or looping symlink, a FIFO, a socket and a device
  (``/dev/null`` stays what it is; write to a file and copy it if you need a
  stream).
* **Normal permissions.** New files get ``0666 & ~umask`` (what ``open(path,
  "w")`` gives), new folders ``0777 & ~umask``.
* **Nothing left behind.** On any exception (including Ctrl-C and SIGTERM, see
  :mod:`p3rlib.cli.commands`) the staging folder is removed. A ``kill -9``
  cannot be caught: its staging folder is removed by the next run that writes
  into the same folder (a staging folder whose owner holds no lock on it any
  more, or whose process is gone, is stale).
* **Messages name the user's path**, never the staging folder.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import re
import secrets
import shutil
import signal
import stat
from collections.abc import Callable, Iterable
from pathlib import Path

__all__ = ["OutputError", "OutputFiles", "write_file", "write_text", "remove_stale"]

_TAG = ".p3rlib-tmp-"
_WRITE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS}
_STALE = re.compile(r"^\..*\.p3rlib-tmp-(\d+)-[0-9a-f]+$")


class OutputError(ValueError):
    """An output that cannot be written; the message names the user's path.

    Examples
    --------
    >>> str(OutputError("cannot write out.csv: Permission denied"))
    'cannot write out.csv: Permission denied'
    """


def _why(e: OSError) -> str:
    return e.strerror or str(e)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(folder) -> list[str]:
    """Remove the staging folders of runs that were killed (``kill -9``) in ``folder``.

    A staging folder is stale when no process holds its lock any more (or, where
    locks are not supported, when its process id is gone). Returns the names removed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> (d / ".res.p3rlib-tmp-999999999-ab12").mkdir()
    >>> remove_stale(d), list(d.iterdir())
    (['.res.p3rlib-tmp-999999999-ab12'], [])
    """
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        m = _STALE.match(name)
        if not m or int(m.group(1)) == os.getpid():
            continue
        path = os.path.join(folder, name)
        try:
            fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
        except OSError:
            continue
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                stale = True
            except BlockingIOError:
                stale = False  # its owner is running
            except OSError:  # no locks on this file system: fall back to the pid
                stale = not _alive(int(m.group(1)))
            if stale:
                shutil.rmtree(path, ignore_errors=True)
                removed.append(name)
        finally:
            os.close(fd)
    return removed


def _block_signals():
    sigs = {signal.SIGINT, signal.SIGTERM}
    if hasattr(signal, "pthread_sigmask"):
        return signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    return None


def _restore_signals(old):
    if old is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


class _Target:
    """One file to write: the user's name, its real location, what is there now."""

    def __init__(self, given):
        self.given = str(given)
        path = Path(given)
        if not self.given:
            raise OutputError("the output path is empty; give a file name")
        if self.given.endswith(os.sep) or not path.name or path.name in (".", ".."):
            raise OutputError(f"{self.given} names a folder; give a file name")
        self.path = path
        self.existing: os.stat_result | None = None
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            st = None
        except OSError as e:
            if e.errno == errno.ENOTDIR:
                raise OutputError(f"cannot write {self.given}: a part of the path is a "
                                  "file, not a folder") from None
            raise OutputError(f"cannot write {self.given}: {_why(e)}") from None
        if st is not None and stat.S_ISLNK(st.st_mode):
            try:
                real = path.resolve(strict=True)
            except (OSError, RuntimeError):
                raise OutputError(f"{self.given} is a dangling or looping symlink; "
                                  "not writing through it") from None
            st = os.stat(real)
            shown = f"{self.given} (a link to {real})"
        else:
            shown = self.given
            # the folder's real location (it may be a symlink or a mount point)
            real = _real_folder(path.parent, self.given) / path.name
        if st is not None:
            if stat.S_ISDIR(st.st_mode):
                raise OutputError(f"{shown} is a folder; give a file name")
            if not stat.S_ISREG(st.st_mode):
                kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else
                        "a socket" if stat.S_ISSOCK(st.st_mode) else "a device")
                raise OutputError(f"{shown} is {kind}, not a regular file; "
                                  "not replacing it")
            self.existing = st
        self.real = real


def _real_folder(folder: Path, given: str) -> Path:
    """``folder`` with symlinks resolved, or, if missing, its path below the real
    nearest existing ancestor (which must be a folder)."""
    missing = []
    p = folder if str(folder) else Path(".")
    while True:
        try:
            st = os.stat(p)
        except FileNotFoundError:
            missing.append(p.name)
            if p.parent == p:
                raise OutputError(f"cannot write {given}: no such folder") from None
            p = p.parent
            continue
        except OSError as e:
            if e.errno == errno.ENOTDIR:
                raise OutputError(f"cannot write {given}: a part of the path is a file, "
                                  "not a folder") from None
            raise OutputError(f"cannot write {given}: {_why(e)}") from None
        if not stat.S_ISDIR(st.st_mode):
            raise OutputError(f"cannot write {given}: {p} is a file, not a folder")
        real = p.resolve()
        for name in reversed(missing):
            real = real / name
        return real


def _existing_ancestor(folder: Path) -> Path:
    while not folder.exists():
        folder = folder.parent
    return folder


class OutputFiles:
    """Write several files all or nothing: stage them, then move them into place.

    Use it as a context manager. Entering checks every target and creates an
    empty staged file for each (see the module docstring for the rules); write
    each file to ``staged[target]``; leaving the block without an exception
    moves every staged file onto its target, leaving it with an exception
    removes them and leaves the targets untouched.

    Parameters
    ----------
    targets : iterable of path
        The files to write (as the user named them).

    Raises
    ------
    OutputError
        A target cannot be written (its message names the target).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with OutputFiles([d / "a.txt", d / "sub" / "b.txt"]) as staged:
    ...     _ = staged[d / "a.txt"].write_text("a")
    ...     _ = staged[d / "sub" / "b.txt"].write_text("b")
    >>> sorted(str(p.relative_to(d)) for p in d.rglob("*"))
    ['a.txt', 'sub', 'sub/b.txt']
    >>> try:
    ...     with OutputFiles([d / "a.txt"]) as staged:
    ...         _ = staged[d / "a.txt"].write_text("half-written")
    ...         raise RuntimeError("the computation failed")
    ... except RuntimeError:
    ...     pass
    >>> (d / "a.txt").read_text()        # the old file is untouched
    'a'
    """

    def __init__(self, targets: Iterable):
        self._targets = [_Target(t) for t in targets]
        reals = [t.real for t in self._targets]
        if len(set(reals)) != len(reals):
            raise OutputError("two outputs name the same file")
        self._staged: dict[str, Path] = {}
        self._dirs: dict[Path, Path] = {}
        self._locks: list[int] = []

    def __enter__(self) -> OutputFiles:
        try:
            for t in self._targets:
                home = _existing_ancestor(t.real.parent)
                if home not in self._dirs:
                    remove_stale(home)
                    self._dirs[home] = self._mkstage(home, t)
                staged = self._dirs[home] / f"{len(self._staged)}-{t.path.name}"
                try:
                    with open(staged, "x"):
                        pass
                except OSError as e:
                    raise OutputError(f"cannot write {t.given}: {_why(e)}") from None
                self._staged[t.given] = staged
        except BaseException:
            self._cleanup()
            raise
        return self

    def _mkstage(self, home: Path, t: _Target) -> Path:
        label = t.path.name[:80]
        name = f".{label}{_TAG}{os.getpid()}-{secrets.token_hex(4)}"
        d = home / name
        try:
            os.mkdir(d, 0o700)
        except OSError as e:
            raise OutputError(f"cannot write {t.given}: {_why(e)}") from None
        try:  # held until this process ends: a later run sees the folder is in use
            fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY)
            self._locks.append(fd)
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            pass
        return d

    def __getitem__(self, target) -> Path:
        """The staged path to write ``target`` to (the same name, in the staging folder)."""
        return self._staged[str(target)]

    def __exit__(self, kind, value, tb):
        try:
            if kind is None:
                self._commit()
            elif isinstance(value, OSError):
                # a writer failed (disk full, ...): name the user's file, not the staged one
                given = {str(p): g for g, p in self._staged.items()}.get(str(value.filename))
                if given is None and value.filename is None and value.errno in _WRITE_ERRORS:
                    given = self._describe()
                if given is not None:
                    raise OutputError(f"cannot write {given}: {_why(value)}") from None
        finally:
            self._cleanup()
        return False

    def _describe(self) -> str:
        if len(self._targets) == 1:
            return self._targets[0].given
        return "the files in " + os.path.commonpath([str(Path(t.given).parent)
                                                     for t in self._targets])

    def _cleanup(self):
        old_mask = _block_signals()  # a second Ctrl-C must not stop the clean-up
        try:
            for d in self._dirs.values():
                shutil.rmtree(d, ignore_errors=True)
            for fd in self._locks:
                with contextlib.suppress(OSError):
                    os.close(fd)
            self._locks = []
            self._dirs = {}
        finally:
            _restore_signals(old_mask)

    def _commit(self):
        old_mask = _block_signals()
        created: list[Path] = []
        done: list[tuple[_Target, Path | None]] = []
        try:
            for t in self._targets:
                _Target(t.given)  # still a regular file or missing (it may have changed)
                missing = []
                p = t.real.parent
                while not p.exists():
                    missing.append(p)
                    p = p.parent
                for folder in reversed(missing):
                    try:
                        os.mkdir(folder)
                    except OSError as e:
                        raise OutputError(f"cannot write {t.given}: {_why(e)}") from None
                    created.append(folder)
            for t in self._targets:
                staged = self._staged[t.given]
                backup = None
                try:
                    st = os.stat(t.real) if t.real.exists() else None
                    if st is not None:
                        os.chmod(staged, stat.S_IMODE(st.st_mode))
                        if (st.st_uid, st.st_gid) != (os.getuid(), os.getgid()):
                            with contextlib.suppress(OSError):
                                os.chown(staged, st.st_uid, st.st_gid)
                        backup = staged.with_name(staged.name + ".old")
                        try:
                            os.link(t.real, backup)
                        except OSError:  # no hard links here: move the old file aside
                            os.rename(t.real, backup)
                            done.append((t, backup))
                            os.rename(staged, t.real)
                            continue
                    os.rename(staged, t.real)
                    done.append((t, backup))
                except OSError as e:
                    raise OutputError(f"cannot write {t.given}: {_why(e)}") from None
        except BaseException:
            for t, backup in reversed(done):  # put the old files back
                with contextlib.suppress(OSError):
                    if backup is not None:
                        os.rename(backup, t.real)
                    else:
                        os.unlink(t.real)
            for folder in reversed(created):
                with contextlib.suppress(OSError):
                    os.rmdir(folder)
            raise
        finally:
            _restore_signals(old_mask)


def write_file(path, write: Callable[[Path], None]) -> None:
    """Write one file by the rules of :class:`OutputFiles`: ``write(staged_path)``, then move.

    Examples
    --------
    >>> import tempfile, pathlib, os
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> write_file(d / "x.txt", lambda p: p.write_text("hello"))
    >>> (d / "x.txt").read_text(), os.listdir(d)
    ('hello', ['x.txt'])
    """
    with OutputFiles([path]) as staged:
        write(staged[path])


def write_text(path, write: Callable) -> None:
    """Text output to an open file, or to a path by :func:`write_file`'s rules.

    ``write(f)`` writes to a text file object: ``path`` itself when it has a
    ``write`` method, else the staged file (UTF-8, ``newline=""`` as :mod:`csv`
    wants), moved onto ``path`` when it is complete.

    Examples
    --------
    >>> import io, tempfile, pathlib
    >>> buf = io.StringIO()
    >>> write_text(buf, lambda f: f.write("a,b"))
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> write_text(d / "x.csv", lambda f: f.write("a,b"))
    >>> buf.getvalue() == (d / "x.csv").read_text()
    True
    """
    if hasattr(path, "write"):
        write(path)
        return

    def staged_write(staged: Path) -> None:
        with staged.open("w", newline="", encoding="utf-8") as f:
            write(f)

    write_file(path, staged_write)
