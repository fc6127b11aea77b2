"""One writer per output directory: an advisory lock file held for as long as a run writes there.

A ``validate --out DIR`` writes every finished speed to ``DIR/points/`` and a ``campaign --out
DIR`` records every task in ``DIR/campaign.sqlite``; two runs writing one directory at once
would each take the other's half-finished work for their own (a resume reusing a point being
written, two clients recording into one store). The first run holds ``DIR/<name>.lock``; a
second one is refused at once with :class:`DirectoryLockedError` (bad input, exit 2) naming
the lock file, what it guards and who holds it, and changes nothing in the directory.

The lock is ``flock`` on the lock file (``msvcrt.locking`` on Windows): the operating system
releases it when the holder exits, however it exits (Ctrl-C, ``kill -9``, a crash), so there
is never a stale lock to delete by hand. The file's text (pid, host, command, start time) is
only what the message shows. Readers (``report``, ``campaign-export``) take no lock.
"""

from __future__ import annotations

import os
import socket
import sys
from datetime import datetime, timezone
from pathlib import Path
from typing import IO, Any

__all__ = ["DirectoryLock", "DirectoryLockedError", "lock_path"]


class DirectoryLockedError(ValueError):
    """Another run writes the directory now; the message names the lock file and its holder."""


def lock_path(directory: str | Path, name: str) -> Path:
    """The lock file of ``name`` (``"validate"``, ``"campaign"``) in ``directory``."""
    return Path(directory) / f".{name}.lock"


def _try_lock(fh: IO[str]) -> bool:
    """Take the exclusive lock on ``fh`` without waiting; False when another holds it."""
    if sys.platform == "win32":  # pragma: no cover - exercised on Windows only
        import msvcrt

        try:
            msvcrt.locking(fh.fileno(), msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    import fcntl

    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


class DirectoryLock:
    """Hold ``DIR/.<name>.lock`` from construction until :meth:`release` (or the ``with`` block's end).

    Parameters
    ----------
    directory : the output directory (created if missing).
    name : what runs there (``"validate"``, ``"campaign"``): the lock file's name and the message's.
    guards : what the lock protects, for the message (``"points/"``, ``"campaign.sqlite"``).
    option : the command-line option that named the directory, for the message.

    Raises
    ------
    DirectoryLockedError
        If another process (or another lock object of this one) holds the lock.
    """

    def __init__(self, directory: str | Path, name: str, *, guards: str, option: str = "--out"):
        self._fh: IO[str] | None = None  # set once held (a refused constructor leaves nothing to release)
        self.path = lock_path(directory, name)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fh = open(self.path, "a+", encoding="utf-8")  # noqa: SIM115 - held open as the lock itself
        if not _try_lock(fh):
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            fh.close()
            raise DirectoryLockedError(
                f"{option} = {str(directory)!r}: another rotorstab {name} is writing there ({holder}); "
                f"its {guards} stays as it is: wait for it to finish or give another {option} "
                f"(lock: {self.path})")
        fh.seek(0)
        fh.truncate()
        started = datetime.now(timezone.utc).isoformat(timespec="seconds")
        fh.write(f"pid {os.getpid()} on {socket.gethostname()}, {' '.join(sys.argv[:2]) or name}, since {started}\n")
        fh.flush()
        self._fh = fh

    @property
    def held(self) -> bool:
        """True until released."""
        return self._fh is not None

    def release(self) -> None:
        """Give the lock up (closing the file releases it); idempotent."""
        if self._fh is not None:
            fh, self._fh = self._fh, None
            fh.close()

    def __enter__(self) -> "DirectoryLock":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.release()

    def __del__(self) -> None:  # a lock dropped without release() must not outlive its object
        self.release()
