"""The one way p3rlib writes files: staged, checked first, all or nothing.

Every file that the library or ``python -m p3rlib`` writes (a run's CSV,
:meth:`p3rlib.studies.SweepResult.save`, the nine files of ``reproduce``) goes
through :class:`OutputFiles` (or :func:`write_file`, its one-file form). It
imports nothing of p3rlib, so every layer may use it (the import contracts in
``pyproject.toml`` keep it at the bottom). The rules:

* **Checked before any work.** Every target is checked when the ``with`` block
  is entered, before anything is computed: an empty placeholder for each file
  is created in a staging folder on the target's own file system, which proves
  that the folder can be written. Names are checked in bytes against the file
  system's limit (``NAME_MAX``, 255 bytes: an 85-character CJK name is at it),
  the target's and those of the folders still to create; the staged names are
  short (a number and the suffix), so a name at the limit stays valid. Refused
  there too: an empty path, a name that ends in ``/``, ``.`` or ``..``, a NUL
  byte, ``..`` through a folder that does not exist, a parent that is a file,
  and this process's own streams (``/dev/stdout``, ``/proc/self/fd/1``).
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
* **One writer at a time.** While its files move into place, a writer holds a
  lock on each target folder (``flock`` on the folder itself, like git's
  ``index.lock`` but released by the kernel when the process ends, even by
  ``kill -9``, so it never goes stale and leaves no file). A second writer into
  the same folder waits for it, at most :data:`LOCK_WAIT` seconds, then stops
  with a one-line error and writes nothing; so the folder holds one run's
  complete set, never a mix of two.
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
* **Messages name the user's path**, never the staging folder, on one line: a
  name with a newline or another control character is quoted as coreutils
  quotes it (:func:`quote`).
* **Scratch space stays inside.** A writer's temporary files (``export``'s
  kernel connection files) go into :meth:`OutputFiles.scratch`, in the staging
  folder, so they go with it.
"""

from __future__ import annotations

import contextlib
import csv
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

__all__ = ["OutputError", "OutputFiles", "write_file", "write_text", "remove_stale",
           "LOCK_WAIT", "quote", "shorten", "output_folder", "read_capped", "read_csv_rows",
           "csv_columns", "read_json"]

#: Seconds a writer waits for another writer's renames into the same folder (they take
#: milliseconds; a writer still renaming after this is stuck, on a hung disk say).
LOCK_WAIT = 30.0

_TAG = ".p3rlib-tmp-"
_WRITE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS}
_STALE = re.compile(r"^\..*\.p3rlib-tmp-(\d+)-[0-9a-f]+$", re.DOTALL)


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


def _lock_folders(folders, shown: str) -> list[int]:
    """Lock each folder (``flock``, in a fixed order), waiting at most :data:`LOCK_WAIT`.

    Returns the open descriptors (closing one releases its lock). A file system
    without locks is written without one, as before.
    """
    import time

    fds: list[int] = []
    try:
        for folder in sorted({str(f) for f in folders}):
            try:
                fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
            except OSError:
                continue
            fds.append(fd)
            deadline = time.monotonic() + LOCK_WAIT
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    if time.monotonic() >= deadline:
                        raise OutputError(
                            f"cannot write {shown}: another run is moving its files into "
                            f"{quote(folder)} (waited {LOCK_WAIT:g} s); try again when it "
                            f"has finished") from None
                    time.sleep(0.05)
                except OSError:  # no locks on this file system
                    break
    except BaseException:
        for fd in fds:
            with contextlib.suppress(OSError):
                os.close(fd)
        raise
    return fds


_NAMED = {"\a": "\\a", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\v": "\\v",
          "\f": "\\f", "\r": "\\r", "\x1b": "\\e"}


def quote(name) -> str:
    """``name`` for a one-line message: as it is when every character prints, else quoted
    as coreutils quotes it (``'a'$'\\n''b'``), bytes that are not UTF-8 as ``\\xHH``.

    Examples
    --------
    >>> quote("res/a.csv")
    'res/a.csv'
    >>> print(quote("res/a\\nb.csv"))
    'res/a'$'\\n''b.csv'
    >>> print(quote(b"x\\xff.csv".decode("utf-8", "surrogateescape")))
    'x'$'\\xff''.csv'
    """
    text = os.fsdecode(name) if isinstance(name, bytes) else str(name)
    if text.isprintable():
        return text
    parts: list[str] = []
    plain, odd = "", ""
    for ch in text:
        if ch.isprintable():
            if odd:
                parts.append(f"$'{odd}'")
                odd = ""
            plain += ch
            continue
        if plain:
            parts.append("'" + plain.replace("'", "'\\''") + "'")
            plain = ""
        code = ord(ch)
        if ch in _NAMED:
            odd += _NAMED[ch]
        elif 0xDC80 <= code <= 0xDCFF:  # a byte that is not UTF-8 (surrogateescape)
            odd += f"\\x{code - 0xDC00:02x}"
        elif code < 0x100:
            odd += f"\\x{code:02x}"
        else:
            odd += f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"
    if plain:
        parts.append("'" + plain.replace("'", "'\\''") + "'")
    if odd:
        parts.append(f"$'{odd}'")
    return "".join(parts)


def shorten(text, limit: int = 80) -> str:
    """``text`` on one line and at most ``limit`` characters (``...`` marks a cut), for
    messages that quote a user's value.

    Examples
    --------
    >>> shorten("x" * 1000, 10)
    'xxxxxxx...'
    """
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


#: Names that are this process's own streams, not files (``--out /dev/stdout``).
_STREAM = re.compile(r"^/(dev/(stdin|stdout|stderr|fd/\d+)|proc/(self|\d+)/fd/\d+)$")


def _name_max(folder) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _check_names(names, folder, shown: str) -> None:
    """Every name of ``names`` (file or folder names to create below ``folder``) fits the
    file system's limit, checked in bytes (an 85-character CJK name is 255 bytes)."""
    limit = _name_max(folder)
    for name in names:
        size = len(os.fsencode(name))
        if size > limit:
            raise OutputError(f"cannot write {shown}: File name too long ({size} bytes; "
                              f"at most {limit} in a name here)")


class _Target:
    """One file to write: the user's name, its real location, what is there now."""

    def __init__(self, given):
        self.given = os.fsdecode(given) if isinstance(given, bytes) else str(given)
        self.shown = shown_given = quote(self.given)
        path = Path(self.given)
        if not self.given:
            raise OutputError("the output path is empty; give a file name")
        if "\0" in self.given:
            raise OutputError(f"{shown_given} holds a NUL byte, which no file name can")
        last = self.given.rsplit(os.sep, 1)[-1]  # as given: Path("x.csv/.").name is x.csv
        if last in ("", ".", "..") or not path.name or path.name in (".", ".."):
            raise OutputError(f"{shown_given} names a folder; give a file name")
        if _STREAM.match(os.path.normpath(os.path.abspath(self.given))):
            raise OutputError(f"{shown_given} is a stream of this process, not a file; "
                              "give a file name (outputs are replaced whole, which a "
                              "stream cannot take)")
        self.path = path
        self.existing: os.stat_result | None = None
        _check_names([path.name], _existing_ancestor(path.parent), shown_given)
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            st = None
        except OSError as e:
            if e.errno == errno.ENOTDIR:
                raise OutputError(f"cannot write {shown_given}: a part of the path is a "
                                  "file, not a folder") from None
            raise OutputError(f"cannot write {shown_given}: {_why(e)}") from None
        if st is not None and stat.S_ISLNK(st.st_mode):
            try:
                real = path.resolve(strict=True)
            except (OSError, RuntimeError):
                try:  # the kernel may still reach something (a pipe behind /proc/.../fd)
                    st = os.stat(path)
                except OSError:
                    raise OutputError(f"{shown_given} is a dangling or looping symlink; "
                                      "not writing through it") from None
                if stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode):
                    raise OutputError(f"{shown_given} is a symlink that cannot be resolved "
                                      "to a path; not writing through it") from None
                real = path
            else:
                st = os.stat(real)
            shown = f"{shown_given} (a link to {quote(real)})"
        else:
            shown = shown_given
            # the folder's real location (it may be a symlink or a mount point)
            real = _real_folder(path.parent, shown_given) / path.name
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
        home = _existing_ancestor(real.parent)
        _check_names([*real.relative_to(home).parts], home, shown_given)


def _real_folder(folder: Path, given: str) -> Path:
    """``folder`` with symlinks resolved, or, if missing, its path below the real
    nearest existing ancestor (which must be a folder); ``given`` is the quoted target."""
    missing = []
    p = folder if str(folder) else Path(".")
    while True:
        try:
            st = os.stat(p)
        except FileNotFoundError:
            if p.name == "..":
                raise OutputError(f"cannot write {given}: it goes up (..) out of "
                                  f"{quote(p.parent)}, which does not exist") from None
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
            raise OutputError(f"cannot write {given}: {quote(p)} is a file, not a folder")
        real = p.resolve()
        for name in reversed(missing):
            real = real / name
        return real


def output_folder(out, option: str = "--out") -> Path:
    """``out`` as the folder a command writes into, checked before any work: not empty
    (``Path("")`` would be the working folder), and a folder if it exists.

    Examples
    --------
    >>> output_folder("")
    Traceback (most recent call last):
        ...
    p3rlib.files.OutputError: --out is empty; give a folder name (. for this folder)
    """
    text = os.fsdecode(out) if isinstance(out, bytes) else str(out)
    if not text:
        raise OutputError(f"{option} is empty; give a folder name (. for this folder)")
    path = Path(text)
    if os.path.lexists(path) and not path.is_dir():
        raise OutputError(f"{option} {quote(text)} exists and is not a folder")
    return path


def _existing_ancestor(folder: Path) -> Path:
    while not folder.exists() and folder != folder.parent:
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
                # a short name (never longer than the target's: a 255-byte name stays
                # valid), with the target's suffix for writers that read it
                suffix = t.path.suffix if len(os.fsencode(t.path.suffix)) <= 16 else ""
                staged = self._dirs[home] / f"{len(self._staged)}{suffix}"
                try:
                    with open(staged, "x"):
                        pass
                except OSError as e:
                    raise OutputError(f"cannot write {t.shown}: {_why(e)}") from None
                self._staged[t.given] = staged
        except BaseException:
            self._cleanup()
            raise
        return self

    def _mkstage(self, home: Path, t: _Target) -> Path:
        # the target's name as a label, printable and cut to 40 bytes (never splitting
        # a character), so the folder's name stays far below NAME_MAX
        label = "".join(c if c.isprintable() and c != "/" else "_" for c in t.path.name)
        raw = label.encode("utf-8", "replace")[:40]
        label = raw.decode("utf-8", "ignore")
        name = f".{label}{_TAG}{os.getpid()}-{secrets.token_hex(4)}"
        d = home / name
        try:
            os.mkdir(d, 0o700)
        except OSError as e:
            raise OutputError(f"cannot write {t.shown}: {_why(e)}") from None
        try:  # held until this process ends: a later run sees the folder is in use
            fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY)
            self._locks.append(fd)
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            pass
        return d

    def scratch(self) -> Path:
        """A folder for the writer's temporary files, inside the staging folder: removed
        with it, and after a ``kill -9`` by the next run into the same folder."""
        d = next(iter(self._dirs.values())) / "scratch"
        d.mkdir(exist_ok=True)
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
                shown = {t.given: t.shown for t in self._targets}
                given = {str(p): shown[g] for g, p in self._staged.items()}.get(
                    str(value.filename))
                if given is None and value.filename is None and value.errno in _WRITE_ERRORS:
                    given = self._describe()
                if given is not None:
                    raise OutputError(f"cannot write {given}: {_why(value)}") from None
        finally:
            self._cleanup()
        return False

    def _describe(self) -> str:
        if len(self._targets) == 1:
            return self._targets[0].shown
        return "the files in " + quote(os.path.commonpath([str(Path(t.given).parent)
                                                           for t in self._targets]))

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
        created: list[Path] = []
        locks: list[int] = []
        try:
            for t in self._targets:
                missing = []
                p = t.real.parent
                while not p.exists():
                    missing.append(p)
                    p = p.parent
                for folder in reversed(missing):
                    try:
                        os.mkdir(folder)
                    except FileExistsError:  # another writer made it meanwhile
                        continue
                    except OSError as e:
                        raise OutputError(f"cannot write {quote(t.given)}: {_why(e)}") from None
                    created.append(folder)
            # one writer at a time per folder (waiting here, Ctrl-C still works)
            locks = _lock_folders([t.real.parent for t in self._targets], self._describe())
            for t in self._targets:
                _Target(t.given)  # still a regular file or missing (it may have changed)
            old_mask = _block_signals()
            try:
                self._renames()
            finally:
                _restore_signals(old_mask)
        except BaseException:
            for folder in reversed(created):
                with contextlib.suppress(OSError):
                    os.rmdir(folder)
            raise
        finally:
            for fd in locks:
                with contextlib.suppress(OSError):
                    os.close(fd)

    def _renames(self):
        """Move every staged file onto its target; on a failure put the old files back."""
        done: list[tuple[_Target, Path | None]] = []
        try:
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
                            _rename(t.real, backup)
                            done.append((t, backup))
                            _rename(staged, t.real)
                            continue
                    _rename(staged, t.real)
                    done.append((t, backup))
                except OSError as e:
                    raise OutputError(f"cannot write {quote(t.given)}: {_why(e)}") from None
        except BaseException:
            for t, backup in reversed(done):  # put the old files back
                with contextlib.suppress(OSError):
                    if backup is not None:
                        os.rename(backup, t.real)
                    else:
                        os.unlink(t.real)
            raise


def _rename(src, dst) -> None:
    """The one rename that moves a file into place (a seam for the concurrency tests)."""
    os.rename(src, dst)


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


# -- reading back what was written: one line for a truncated or binary file -----------------

def read_capped(path, limit: int, what: str) -> str:
    """The UTF-8 text of ``path``, reading at most ``limit`` (+ 1) bytes: a larger file (or
    an endless one, ``/dev/zero``) is refused unread, with a one-line ValueError that names
    ``what`` it should have been ("scenario file"), as is a file that is missing, cannot be
    read or is not UTF-8.

    Examples
    --------
    >>> read_capped("/dev/zero", 1000, "scenario file")
    Traceback (most recent call last):
        ...
    ValueError: scenario file /dev/zero is larger than 1,000 bytes: not reading it
    """
    shown = quote(path)
    try:
        with open(path, "rb") as f:
            raw = f.read(limit + 1)
    except FileNotFoundError:
        raise ValueError(f"{what} not found: {shown}") from None
    except OSError as e:
        raise ValueError(f"cannot read {what} {shown}: {_why(e)}") from None
    if len(raw) > limit:
        raise ValueError(f"{what} {shown} is larger than {limit:,} bytes: not reading it")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{what} {shown} is not UTF-8 text (byte {e.start})") from None


def read_csv_rows(path, what: str) -> list[tuple[int, list[str]]]:
    r"""The non-empty rows of the CSV file ``path`` with their line numbers; a file that is
    not UTF-8 text or not CSV (a binary file) is a one-line ValueError that says it is not
    ``what`` ("a result CSV").

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "x.csv"
    >>> _ = p.write_bytes(b"t,x\n0,\x89PNG")
    >>> read_csv_rows(p, "a result CSV")
    Traceback (most recent call last):
        ...
    ValueError: /.../x.csv is not a result CSV: byte 6 is not UTF-8 text (a binary file?)
    """
    shown = quote(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            return [(reader.line_num, r) for r in reader if r]
    except UnicodeDecodeError as e:
        raise ValueError(f"{shown} is not {what}: byte {e.start} is not UTF-8 text "
                         f"(a binary file?)") from None
    except csv.Error as e:
        raise ValueError(f"{shown} is not {what}: {shorten(e, 120)}") from None


def csv_columns(path, header: list[str], body, text=("condition",)) -> dict:
    """Columns by name from rows ``(line, fields)`` under ``header``: the ``text`` columns
    as str, the others float. A row of another length (a truncated file) or a field that
    is no number is a one-line ValueError naming the line and the column.

    Examples
    --------
    >>> csv_columns("x.csv", ["t", "x"], [(2, ["0", "1.5"]), (3, ["0.1"])])
    Traceback (most recent call last):
        ...
    ValueError: x.csv: line 3 has 1 field, the header 2 (a truncated file?)
    """
    import numpy as np

    for line, r in body:
        if len(r) != len(header):
            raise ValueError(f"{quote(path)}: line {line} has {len(r)} "
                             f"field{'s' if len(r) != 1 else ''}, the header {len(header)} "
                             f"(a truncated file?)")
    out = {}
    for i, name in enumerate(header):
        col = [r[i] for _, r in body]
        if name in text:
            out[name] = np.array(col, dtype=str)
            continue
        try:
            out[name] = np.array(col, dtype=float)
        except ValueError:
            k = next(k for k, v in enumerate(col) if not _is_float(v))
            raise ValueError(f"{quote(path)}: line {body[k][0]}, column {shorten(name, 40)}: "
                             f"{shorten(repr(col[k]), 40)} is not a number") from None
    return out


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True



class _HugeInteger:
    """An integer literal too long for :class:`int` (over 4300 digits): read, then refused
    by every number check (it is not a number)."""

    def __init__(self, digits: int):
        self.digits = digits

    def __repr__(self) -> str:
        return f"an integer of {self.digits} digits"


class _DuplicateKey(ValueError):
    """A JSON object that names a key twice (JSON would keep the last, silently)."""


def _unique_keys(pairs) -> dict:
    """``object_pairs_hook`` of :func:`json.loads`: a dict, or ``_DuplicateKey``."""
    out: dict = {}
    for k, v in pairs:
        if k in out:
            raise _DuplicateKey(k)
        out[k] = v
    return out


def _json_int(text: str):
    """``parse_int`` of :func:`json.loads`: Python refuses to convert over 4300 digits."""
    digits = len(text.lstrip("-"))
    return int(text) if digits <= 4000 else _HugeInteger(digits)


def read_json(path, limit: int, what: str, deep: str = ""):
    """The JSON value in ``path`` (at most ``limit`` bytes, :func:`read_capped`), or a
    one-line ValueError naming ``what`` and the file: not JSON (with line and column), a
    key given twice, nested too deeply (``deep`` says what the file should hold), or an
    integer literal too long to convert.

    The reader of the P3R's scenarios (:func:`p3rlib.p3r.load_scenario`) and of the
    arms' (:func:`p3rlib.arms.scenario_files.load_arm_scenario`). An integer of over
    4000 digits is read as a placeholder that no number check accepts.

    Examples
    --------
    >>> import os, tempfile
    >>> f = os.path.join(tempfile.mkdtemp(), "s.json")
    >>> with open(f, "w") as fh:
    ...     _ = fh.write('{"dt": 0.01, "dt": 0.02}')
    >>> read_json(f, 1000, "scenario file")
    Traceback (most recent call last):
        ...
    ValueError: scenario file ... gives the key 'dt' twice; give each key once (JSON would \
keep the last silently)
    """
    import json

    text = read_capped(path, limit, what)
    shown = quote(path)
    try:
        return json.loads(text, parse_int=_json_int, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as e:
        raise ValueError(f"{what} {shown} is not valid JSON: {e.msg} at line {e.lineno} "
                         f"column {e.colno}") from None
    except _DuplicateKey as e:
        raise ValueError(f"{what} {shown} gives the key {shorten(repr(e.args[0]), 40)} twice; "
                         f"give each key once (JSON would keep the last silently)") from None
    except RecursionError:
        raise ValueError(f"{what} {shown} is nested too deeply to read{deep}") from None
    except ValueError as e:  # e.g. an integer literal of more than 4300 digits
        raise ValueError(f"{what} {shown} cannot be read: {shorten(e, 200)}") from None
