"""Files that survive a crash, a power loss or a second process: the one place
the core writes, reads back and locks its files.

    write_json(path, {"a": 1})              # whole or not at all, fsynced
    write_checked_json(path, {"a": 1})      # with a SHA-256 of its content
    write_npz(path, {"x": array})
    document = read_json(path, "the run's settings")   # FileFormatError names the file
    digest = sha256_of(path)
    with FolderLock(folder, "run"):         # one process at a time per folder
        ...

Sharp edges:

- A write goes to a temporary file beside the target (``.<name>.<random>.tmp``),
  which is flushed and fsynced, renamed over the target, and the folder is
  fsynced too: after a crash or a power loss the target holds either its old
  or its new content, never a part. `remove_temporaries` deletes the
  temporaries a killed process left; call it only while holding the folder's
  lock, when nobody else can be writing one.
- Files get the permissions a plain ``open(path, "w")`` gives: a new file
  follows the umask, a replaced file keeps its mode.
- The lock is an OS lock (``fcntl.flock``; ``msvcrt.locking`` on Windows) on
  ``<folder>/.lock``, which also records the holder's pid and host. The OS
  drops it when the holder dies, so a lock file left by a killed process is
  taken over without asking anyone to delete it.
- Only regular files are replaced: a symbolic link, a FIFO, a device or a
  folder where a file is to be written is refused (NotRegularFileError) and
  left as it is, so that a link in a folder received from elsewhere, or a
  path like /dev/full, never redirects or replaces anything. The lock file is
  opened without following a link (O_NOFOLLOW) and must be a regular file.
  Reading refuses FIFOs and devices too (read_text_file): one would block
  or never end.
- Errors of the file system (no space, no permission) are raised as OSError;
  the command line turns them into one ``error:`` line.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import socket
import stat
import sys
from collections.abc import Callable
from pathlib import Path

LOCK_NAME = ".lock"
_TEMPORARY_SUFFIX = ".tmp"


class FileFormatError(ValueError):
    """A file that is missing, unreadable or not what was expected; the message names it."""


class FolderBusyError(OSError):
    """Another live process holds the folder's lock; the message names it."""


class NotRegularFileError(FileFormatError):
    """A symbolic link, FIFO, device or folder where a regular file is to be
    written or read; the message names it and its kind."""


def file_kind(mode: int) -> str:
    """What a file of `mode` (st_mode) is, for a message."""
    for test, name in (
        (stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _not_regular(path: Path, mode: int, advice: str) -> NotRegularFileError:
    kind = file_kind(mode)
    if stat.S_ISLNK(mode):
        try:
            kind += f" (to {os.readlink(path)})"
        except OSError:
            pass
    return NotRegularFileError(f"{path}: {kind}, not a regular file; {advice}")


def check_replaceable(path) -> None:
    """Refuse (NotRegularFileError) to write `path` unless it is absent or a
    regular file: never through a link, onto a FIFO, a device or a folder."""
    path = Path(path)
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    if not stat.S_ISREG(mode):
        raise _not_regular(
            path, mode, "only a regular file is replaced, so nothing was written there: give "
            "another path")


# --- writing ---------------------------------------------------------------------


def _temporary_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.urandom(4).hex()}{_TEMPORARY_SUFFIX}")


def fsync_folder(folder) -> None:
    """Make a rename or a new file in `folder` survive a power loss."""
    if sys.platform == "win32":  # folders cannot be opened (or fsynced) there
        return
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def write_with(path, write: Callable[[object], None], binary: bool) -> Path:
    """Write `path` whole or not at all: `write(stream)` fills a temporary file
    (text streams are UTF-8), which then replaces `path` (see the module docstring)."""
    path = Path(path)
    check_replaceable(path)
    temporary = _temporary_path(path)
    try:
        mode = path.stat().st_mode & 0o7777
    except FileNotFoundError:
        mode = None
    try:
        # 0o666 before the umask: what open(path, "w") gives a new file
        descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with os.fdopen(descriptor, "wb" if binary else "w", encoding=None if binary else "utf-8") \
                as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
        if mode is not None:
            os.chmod(temporary, mode)
        os.replace(temporary, path)
    except BaseException as error:
        temporary.unlink(missing_ok=True)
        if isinstance(error, OSError) and str(error.filename) in ("None", str(temporary)):
            error.filename = str(path)  # the file the user knows, not our temporary
        raise
    fsync_folder(path.parent)
    return path


def make_parent_folder(path) -> None:
    """Make the folder `path` goes into; a file in its way is an ENOTDIR naming it."""
    parent = Path(path).parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:  # what mkdir says of a file on the way
        blocking = next(p for p in (parent, *parent.parents) if p.exists() and not p.is_dir())
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(blocking)) \
            from None


def write_text(path, text: str) -> Path:
    return write_with(path, lambda stream: stream.write(text), binary=False)


def write_bytes(path, data: bytes) -> Path:
    return write_with(path, lambda stream: stream.write(data), binary=True)


def write_json(path, document) -> Path:
    """`document` as indented JSON (NaN and infinity refused: JSON has neither)."""
    text = json.dumps(document, indent=1, allow_nan=False) + "\n"
    return write_text(path, text)


def write_npz(path, arrays: dict) -> Path:
    import numpy as np

    # built in memory first: numpy's zip writer turns a full disk into "seek of
    # closed file", a plain write reports ENOSPC
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return write_bytes(path, buffer.getvalue())


def copy_file(source, target) -> Path:
    """Copy `source` onto `target` atomically."""
    with open(source, "rb") as stream:
        return write_with(target, lambda out: _copy_stream(stream, out), binary=True)


def _copy_stream(source, target) -> None:
    for block in iter(lambda: source.read(1 << 20), b""):
        target.write(block)


def remove_temporaries(folder) -> list[Path]:
    """Delete the temporary files a killed writer left in `folder` (hold its lock)."""
    removed = []
    for path in Path(folder).glob(f".*{_TEMPORARY_SUFFIX}"):
        if path.is_file():
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed


def is_own_leftover(path: Path) -> bool:
    """A file the core leaves in a folder it works on (the lock, a killed
    writer's temporary), which does not make the folder anyone's."""
    return path.name == LOCK_NAME or (path.name.startswith(".")
                                      and path.name.endswith(_TEMPORARY_SUFFIX))


def folder_contents(folder: Path, limit: int = 5) -> str:
    """'a, b/, c and 3 more': what `folder` holds, for a message."""
    names = sorted(p.name + ("/" if p.is_dir() else "") for p in Path(folder).iterdir())
    more = f" and {len(names) - limit} more" if len(names) > limit else ""
    return ", ".join(names[:limit]) + more


def check_output_folder(folder, is_own: Callable[[Path], bool], what: str, own: str) -> None:
    """Refuse (FileFormatError) to write `what` into `folder` unless it is new,
    empty (but for our own lock or temporaries) or, by `is_own(folder)`, one
    of this kind (`own`, e.g. "a comparison report"): never a folder of
    anyone else's files, never through a link."""
    folder = Path(folder)
    if folder.is_symlink():
        raise FileFormatError(
            f"{folder}: a symbolic link (to {os.readlink(folder)}); give the folder itself, or "
            f"another folder for {what}"
        )
    if not folder.exists():
        return
    if not folder.is_dir():
        raise FileFormatError(f"{folder}: a file, not a folder; choose another folder for {what}")
    if all(is_own_leftover(path) for path in folder.iterdir()) or is_own(folder):
        return
    raise FileFormatError(
        f"{folder}: not empty ({folder_contents(folder)}) and not {own}; choose a new or empty "
        f"folder for {what} (nothing in it was changed)"
    )


# --- reading ---------------------------------------------------------------------


def sha256_of(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def sha256_of_json(document) -> str:
    """The SHA-256 of a JSON document in its canonical form (sorted keys, no
    spaces): a checksum a document can carry of its own other fields."""
    text = json.dumps(document, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def write_checked_json(path, document: dict) -> Path:
    """`document` plus a "sha256" of its own content (sha256_of_json), so that
    a hand edit or a flipped bit is found when it is read back (read_checked_json).
    A "sha256" that `document` still carries (read from an older file) is replaced,
    never hashed: the file always passes its own check."""
    document = {key: value for key, value in document.items() if key != "sha256"}
    return write_json(path, {**document, "sha256": sha256_of_json(document)})


def read_checked_json(path, what: str) -> dict:
    """A JSON object written by write_checked_json, its checksum verified and removed."""
    return verified(path, read_json(path, what), what)


def check_format(path, document: dict, expected: str, versions: tuple[int, ...], what: str,
                 advice: str = "") -> None:
    """FileFormatError unless `document` (read from `path`) is a frog_addon
    `what` of format `expected` in one of `versions`; `advice` ends the message."""
    advice = f"; {advice}" if advice else ""
    if document.get("format") != expected:
        raise FileFormatError(
            f"{path}: not a frog_addon {what} (format {document.get('format')!r}){advice}"
        )
    if document.get("version") not in versions:
        raise FileFormatError(
            f"{path}: {what} format version {document.get('version')!r} is not one of "
            f"{versions}{advice}"
        )


def verified(path, document: dict, what: str) -> dict:
    """`document` (read from `path`) without its "sha256", which must match its content."""
    document = dict(document)
    recorded = document.pop("sha256", None)
    if recorded != sha256_of_json(document):
        raise FileFormatError(
            f"{path}: its content does not match its SHA-256 ({what} was edited by hand or "
            "damaged); restore the file, or start again"
        )
    return document


def read_text_file(path) -> str:
    """The UTF-8 text of the regular file `path` (a link to one is fine); a
    FIFO, a device or a folder is refused (NotRegularFileError) without
    waiting on it, a file too big for memory is an OSError (ENOMEM)."""
    path = Path(path)
    # O_NONBLOCK: opening a FIFO with no writer must not wait for one
    descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        mode = os.fstat(descriptor).st_mode
        if not stat.S_ISREG(mode):
            if stat.S_ISDIR(mode):
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
            raise _not_regular(path, mode, "give the path of a file saved on disk")
        with os.fdopen(descriptor, "rb", closefd=False) as stream:
            try:
                data = stream.read()
            except MemoryError:
                raise OSError(errno.ENOMEM, "too big to read into memory", str(path)) from None
    finally:
        os.close(descriptor)
    return data.decode("utf-8")


def read_json(path, what: str) -> dict:
    """The JSON object in `path`; FileFormatError says what is wrong with which file."""
    path = Path(path)
    try:
        text = read_text_file(path)
    except NotRegularFileError as error:
        raise FileFormatError(f"{error} ({what})") from None
    except FileNotFoundError:
        raise FileFormatError(f"{path}: missing ({what})") from None
    except IsADirectoryError:
        raise FileFormatError(f"{path}: a folder, not a file ({what})") from None
    except (OSError, UnicodeDecodeError) as error:
        raise FileFormatError(f"{path}: cannot read {what}: {error}") from None
    document = parse_json(text, f"{path}", what)
    if not isinstance(document, dict):
        raise FileFormatError(f"{path}: {what} must be a JSON object")
    return document


def parse_json(text: str, source: str, what: str):
    """json.loads with every failure (bad syntax, absurd nesting, huge integers)
    as a FileFormatError naming `source`."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise FileFormatError(
            f"{source}: not valid JSON ({error.msg} at line {error.lineno}, column "
            f"{error.colno}); {what} is corrupt"
        ) from None
    except RecursionError:
        raise FileFormatError(f"{source}: JSON nested too deeply to be {what}") from None
    except ValueError as error:  # e.g. an integer of more digits than Python converts
        raise FileFormatError(f"{source}: not readable as {what}: {error}") from None


# --- the folder lock ----------------------------------------------------------------


class FolderLock:
    """An exclusive lock on a folder, held by this process while in `with`
    (see the module docstring). `what` names the folder's content in messages."""

    def __init__(self, folder, what: str = "folder"):
        self.path = Path(folder) / LOCK_NAME
        self.what = what
        self._descriptor: int | None = None

    def __enter__(self) -> FolderLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> bool:
        self.release()
        return False

    def acquire(self) -> None:
        if self._descriptor is not None:
            raise RuntimeError(f"{self.path}: already held by this object")
        while True:
            descriptor = self._open()
            if not _try_lock(descriptor):
                holder = _read_holder(descriptor)
                os.close(descriptor)
                raise FolderBusyError(
                    f"{self.path.parent}: another process ({holder}) is working on this "
                    f"{self.what}; wait for it to end, or stop it"
                )
            if _same_file(descriptor, self.path):
                break
            # the holder before us removed the file between our open and lock
            os.close(descriptor)
        os.ftruncate(descriptor, 0)
        os.write(descriptor, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        self._descriptor = descriptor

    def _open(self) -> int:
        """The lock file, opened without following a link and checked to be a
        regular file: a .lock that is a link (a folder received from
        elsewhere) must not truncate what it points to."""
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) \
            | getattr(os, "O_NONBLOCK", 0)
        try:
            descriptor = os.open(self.path, flags, 0o666)
        except OSError as error:
            if error.errno != errno.ELOOP and not isinstance(error, IsADirectoryError):
                raise
            raise _not_regular(self.path, os.lstat(self.path).st_mode, self._advice) from None
        mode = os.fstat(descriptor).st_mode
        if not stat.S_ISREG(mode):
            os.close(descriptor)
            raise _not_regular(self.path, mode, self._advice)
        return descriptor

    @property
    def _advice(self) -> str:
        return (f"the {self.what}'s lock must be a plain file (a folder copied from elsewhere "
                f"may carry a link), nothing was changed: remove {self.path} and run again")

    def release(self, moved_to=None) -> None:
        """Drop the lock; `moved_to`: the folder has been renamed to it meanwhile."""
        if self._descriptor is None:
            return
        if moved_to is not None:
            self.path = Path(moved_to) / LOCK_NAME
        if sys.platform != "win32":  # an open file cannot be deleted there
            self.path.unlink(missing_ok=True)
        os.close(self._descriptor)  # closing drops the OS lock
        self._descriptor = None


def _try_lock(descriptor: int) -> bool:
    if sys.platform == "win32":
        import msvcrt

        try:
            msvcrt.locking(descriptor, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    import fcntl

    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _same_file(descriptor: int, path: Path) -> bool:
    if sys.platform == "win32":
        return True
    try:
        on_disk = path.stat()
    except FileNotFoundError:
        return False
    held = os.fstat(descriptor)
    return (held.st_dev, held.st_ino) == (on_disk.st_dev, on_disk.st_ino)


def _read_holder(descriptor: int) -> str:
    try:
        text = os.pread(descriptor, 200, 0).decode("utf-8", "replace").strip()
    except (OSError, AttributeError):  # no pread on Windows
        text = ""
    return text or "its pid unknown"
