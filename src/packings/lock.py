"""One writer per output: an exclusive lock on RUN.h5.lock for the whole of a run.

The lock is an `flock` on the lock file, so the kernel releases it when its holder dies (kill -9,
a node's crash): a lock file left behind by a killed process is locked by nobody and is taken
over by the next run, and only a live process can hold it. The file's text names the holder
(pid, host, start time) for the message a second writer gets. It is removed when the run ends;
the inode check on taking it makes that removal race-free (a writer that locked a file which was
removed meanwhile tries again on the new one).
"""

from __future__ import annotations

import errno
import fcntl
import os
import socket
import time
from pathlib import Path

from packings.config import ConfigError


class OutputBusy(ConfigError):
    """Another live process holds the output's lock."""


def lock_path(output: str | Path) -> Path:
    output = Path(output)
    return output.with_name(output.name + ".lock")


def _holder(path: Path) -> str:
    try:
        text = path.read_text().strip()
    except OSError:
        text = ""
    return text or "an unknown process"


class OutputLock:
    """Context manager: `with OutputLock(output): ...` holds RUN.h5.lock or raises OutputBusy at
    once (nothing else is touched: the lock file is created only if absent and written only once
    held)."""

    ATTEMPTS = 5  # retries when the lock file is replaced between opening and locking it

    def __init__(self, output: str | Path):
        self.output = Path(output)
        self.path = lock_path(output)
        self._fd: int | None = None

    def acquire(self) -> None:
        for _ in range(self.ATTEMPTS):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise
                raise OutputBusy(
                    f"output {self.output} is being written by another run "
                    f"({_holder(self.path)}, lock {self.path}); wait for it to end or stop it, "
                    "or choose another output") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # removed by the writer that just finished: lock the new file
        else:
            raise OutputBusy(f"output {self.output}: could not take the lock {self.path}")
        os.ftruncate(fd, 0)
        os.write(fd, (f"pid {os.getpid()} on {socket.gethostname()}, since "
                      f"{time.strftime('%Y-%m-%d %H:%M:%S')}\n").encode())
        self._fd = fd

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)  # while still held: nobody can be inside
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> bool:
        self.release()
        return False
