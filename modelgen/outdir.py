"""The output folder of ``modelgen build``: its lock, atomic writes and swaps, and what killed builds leave.

- :func:`out_lock` serializes builds into one folder (``flock`` on ``<out>/.modelgen.lock``);
- :func:`remove_leftovers` removes the staging folders and temporary files of killed builds;
- :func:`atomic_write` writes a file through a temporary name and a rename;
- :func:`swap` puts a staged package in place with one ``renameat2(RENAME_EXCHANGE)`` (Linux), so a
  reader sees the old or the new package, never none (fallback elsewhere: two renames);
- :func:`kill_point` is the test hook that kills a build at a named phase (``$MODELGEN_TEST_KILL_AT``).

Modes follow the process umask, as a plain ``open()`` would. See "Atomic and serialized builds" in
docs/developers.md.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import functools
import os
import platform
import re
import secrets
import shutil
import signal
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

from modelgen.errors import BuildError

LOCK_NAME = ".modelgen.lock"
KILL_ENV = "MODELGEN_TEST_KILL_AT"
KILL_PHASES = ("locked", "support", "staging", "staged", "verified", "exchanged")
# what killed builds leave in <out>/ (.<name>.old-<pid> from builds before the exchange rename)
_LEFTOVER = re.compile(r"\.stage-.+|\.[^.].*\.old-\d+|\.(?:__init__|_support|_c_support)\.py\..+")
_LEFTOVER_IN_PACKAGE = re.compile(r"\._.+\.so\..+")  # a C library being copied in by compile_library
_AT_FDCWD, _RENAME_EXCHANGE = -100, 2
_SYS_RENAMEAT2 = {"x86_64": 316, "aarch64": 276, "riscv64": 276, "i686": 353, "i386": 353, "armv7l": 382}


def shown_path(path: Path) -> str:
    """``path`` as shown to the user: relative to the working directory when inside it.

    Parameters
    ----------
    path : Path
        Any path.

    Returns
    -------
    str
        The relative POSIX path, else ``str(path)``.
    """
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(path)


def prepare_out(out: Path) -> Path:
    """Create the output folder ``out`` (and its parents) if missing.

    Parameters
    ----------
    out : Path
        The output folder.

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    BuildError
        ``out`` or one of its parents exists and is not a folder, or ``out`` cannot be created.
    """
    blocker = next((p for p in (out, *out.parents) if p.exists()), None)
    if blocker is not None and not blocker.is_dir():
        raise BuildError(f"{out}: {'exists and ' if blocker == out else f'{blocker} '}is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BuildError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    return out


@contextlib.contextmanager
def out_lock(out: Path, log: Callable[[str], None] = print) -> Iterator[None]:
    """Hold the lock that serializes builds into ``out``: ``flock`` on ``out/.modelgen.lock``.

    Blocks (saying so once through ``log``) while another build holds it. The holder unlinks the
    file on release, so a waiter that then wins the lock on the unlinked file tries again on the
    file now at the path; a killed holder leaves the file, its lock dies with the process.

    Parameters
    ----------
    out : Path
        The output folder (existing).
    log : callable, optional
        Receives the one "waiting for another build" line.
    """
    path = out / LOCK_NAME
    waited = False
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if not waited:
                    log(f"waiting for another build of {shown_path(out)}")
                    waited = True
                fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                current = os.path.samestat(os.fstat(fd), os.stat(path))
            except FileNotFoundError:
                current = False
        except BaseException:
            os.close(fd)
            raise
        if current:
            break
        os.close(fd)
    try:
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        os.close(fd)


def remove_leftovers(out: Path, log) -> None:
    """Remove staging folders and temporary files of killed builds (only call with the lock held).

    Parameters
    ----------
    out : Path
        The output folder.
    log : callable
        Receives one line when something was removed.
    """
    found = [p for p in out.iterdir() if _LEFTOVER.fullmatch(p.name)]
    for pkg in out.iterdir():
        if pkg.is_dir() and not pkg.is_symlink() and not pkg.name.startswith("."):
            found += [p for p in pkg.iterdir() if _LEFTOVER_IN_PACKAGE.fullmatch(p.name)]
    for p in found:
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
    if found:
        log(f"removed {len(found)} leftover(s) of interrupted builds in {shown_path(out)}")


def kill_point(phase: str) -> None:
    """Test hook: SIGKILL this process at ``phase`` (one of KILL_PHASES) when $MODELGEN_TEST_KILL_AT is it.

    Parameters
    ----------
    phase : str
        The phase reached, one of ``KILL_PHASES``.
    """
    if os.environ.get(KILL_ENV) == phase:
        os.kill(os.getpid(), signal.SIGKILL)


def new_entry(folder: Path, prefix: str, create: Callable[[Path], object]):
    """``(path, create(path))`` for a fresh random name ``folder/prefix<hex>``.

    Parameters
    ----------
    folder : Path
        Folder of the new entry.
    prefix : str
        Start of the entry's name.
    create : callable
        Creates the entry at a path, raising FileExistsError when it exists (then another name is tried).

    Returns
    -------
    tuple
        ``(path, create(path))``.
    """
    while True:
        path = folder / f"{prefix}{secrets.token_hex(4)}"
        try:
            return path, create(path)
        except FileExistsError:
            continue


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` via a temporary file and a rename; mode as a plain open() gives.

    Parameters
    ----------
    path : Path
        The file to write (left alone when it already holds ``text``).
    text : str
        The file's new content.
    """
    data = text.encode("utf-8")
    with contextlib.suppress(OSError):
        if path.read_bytes() == data:
            return
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC
    tmp, fd = new_entry(path.parent, f".{path.name}.", lambda p: os.open(p, flags, 0o666))  # umask applies
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        kill_point("support")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def swap(new: Path, target: Path) -> None:
    """Put the folder ``new`` at ``target``; a previous ``target`` ends up inside ``new``'s parent.

    One atomic exchange rename when the system has it (the old package then sits at ``new``),
    else the fallback: two renames, with a moment in between where ``target`` is missing.

    Parameters
    ----------
    new : Path
        The staged folder.
    target : Path
        Where it goes.
    """
    if not os.path.lexists(target):
        os.rename(new, target)
    elif not exchange(new, target):
        os.rename(target, new.with_name(f".{target.name}.old"))
        os.rename(new, target)
    kill_point("exchanged")


@functools.cache
def _renameat2() -> Callable | None:
    """Linux ``renameat2``: the libc wrapper (glibc >= 2.28), else ``syscall(SYS_renameat2, ...)``, else None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None
    args = (ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint)
    if hasattr(libc, "renameat2"):
        fn = libc.renameat2
        fn.argtypes, fn.restype = args, ctypes.c_int
        return fn
    number = _SYS_RENAMEAT2.get(platform.machine())
    if number is None:
        return None
    libc.syscall.restype = ctypes.c_long
    return lambda *a: libc.syscall(ctypes.c_long(number), *(t(v) for t, v in zip(args, a)))


def exchange(a: Path, b: Path) -> bool:
    """Atomically exchange the entries ``a`` and ``b``; False when the system or file system cannot.

    Parameters
    ----------
    a : Path
        One existing entry.
    b : Path
        The other existing entry.

    Returns
    -------
    bool
        True when exchanged, False when exchange renames are not supported.

    Raises
    ------
    OSError
        The exchange rename fails for another reason.
    """
    fn = _renameat2()
    if fn is None:
        return False
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(a), None, str(b))
