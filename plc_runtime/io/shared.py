"""Where the scan meets its helper processes: shared-memory areas that never block the scan.

Why processes: the scan thread must be the only busy Python thread of the runtime's process.
Another thread holding the GIL (a Modbus client waiting on the plant, a tag server answering five
clients) delays the scan by its switch interval at each hand-over, and when the machine is loaded
the holder can be preempted while it holds the GIL, delaying the scan by milliseconds. So the
field-device exchange and the tag server run in child processes, and meet the scan here.

An `Area` is a byte range with a sequence number in front (a seqlock): the writer makes the number
odd, copies the bytes, makes it even again; a reader that sees an odd or changed number tries again
(`read`) or keeps what it had (`try_read`), so neither side ever waits for the other. This relies
on stores becoming visible in program order, as x86-64 guarantees; on a weakly ordered CPU (ARM)
a read may, rarely, mix two consecutive writes of an area.
A `Helper` is the child process itself, started as `python -m MODULE` (not multiprocessing, whose
spawn re-imports the caller's main module): its stdin wakes it up or carries messages, and its
end-of-file, when the runtime stops or its process dies (even by kill -9), ends the helper.
"""

from __future__ import annotations

import base64
import contextlib
import mmap
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import time
from collections import deque
from collections.abc import Callable, Iterator

SEQ = struct.Struct("<Q")
SHM_DIR = "/dev/shm"
READ_TRIES = 100
HELPER_START_S = 30.0  # a helper imports pymodbus before it answers


class Area:
    """A seqlock over `size` bytes at `offset` of a shared buffer."""

    def __init__(self, buf: memoryview, offset: int, size: int) -> None:
        self._buf = buf
        self._seq_at = offset
        self._data = buf[offset + SEQ.size : offset + SEQ.size + size]
        self.size = size

    @staticmethod
    def span(size: int) -> int:
        """Bytes an area of `size` data bytes takes, rounded up so the next one stays aligned."""
        return SEQ.size + (size + 7) // 8 * 8

    def release(self) -> None:
        self._data.release()

    @property
    def seq(self) -> int:
        return SEQ.unpack_from(self._buf, self._seq_at)[0]

    def write(self, data: bytes | bytearray | memoryview) -> None:
        """Replace the first len(data) bytes (one writer per area)."""
        seq = self.seq
        SEQ.pack_into(self._buf, self._seq_at, seq + 1)
        self._data[: len(data)] = data
        SEQ.pack_into(self._buf, self._seq_at, seq + 2)

    def try_read(self, size: int | None = None) -> tuple[int, bytes] | None:
        """(sequence, the first `size` bytes) of a complete write, or None when one is in progress."""
        before = self.seq
        if before & 1:
            return None
        data = bytes(self._data[:size])
        return (before, data) if self.seq == before else None

    def read(self, size: int | None = None) -> tuple[int, bytes]:
        """Like try_read, for the helper side, which may wait: retries, then takes the bytes as
        they are (a writer that stalled mid-write for READ_TRIES attempts has died)."""
        for _ in range(READ_TRIES):
            got = self.try_read(size)
            if got is not None:
                return got
            os.sched_yield()
        return self.seq, bytes(self._data[:size])


class Segment:
    """Shared memory cut into areas: a file in /dev/shm, unlinked at once, mapped by both processes.

    The creator passes `fd` to the helper process (Helper's pass_fds), which maps it by number;
    nothing is left behind, even when a process is killed. A plain file mapping rather than
    multiprocessing's SharedMemory, whose resource tracker unlinks the block when a child exits."""

    def __init__(self, sizes: list[int], fd: int | None = None) -> None:
        total = sum(Area.span(s) for s in sizes) or 8
        if fd is None:
            fd, path = tempfile.mkstemp(prefix="plclab-", dir=SHM_DIR if os.path.isdir(SHM_DIR) else None)
            os.unlink(path)
            os.ftruncate(fd, total)
        self.fd = fd
        self._map = mmap.mmap(fd, total)
        self.sizes = sizes
        buf = memoryview(self._map)
        self._buf = buf
        self.areas: list[Area] = []
        offset = 0
        for size in sizes:
            self.areas.append(Area(buf, offset, size))
            offset += Area.span(size)

    def close(self) -> None:
        for area in self.areas:
            area.release()
        self.areas = []
        self._buf.release()
        self._map.close()
        os.close(self.fd)


class Helper:
    """A helper process, `python -m MODULE CONFIG`: the runtime's end of its two pipes.

    CONFIG is the pickled `config` (base64), read by `helper_config`; it names the number of the
    `segment`'s file, which the helper inherits. The helper's stdin carries
    wake-up bytes (`ring`, never blocking: a full pipe already means "wake up") or pickled
    messages (`send`); its stdout carries text lines back (`line`, `lines`). Closing stdin tells
    the helper to finish, and the kernel closes it too when the runtime's process dies."""

    def __init__(self, module: str, config: object, what: str, segment: Segment) -> None:
        self.what = what
        arg = base64.b64encode(pickle.dumps(config)).decode()
        self._proc = subprocess.Popen([sys.executable, "-m", module, arg], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, bufsize=0, pass_fds=(segment.fd,))  # fmt: skip
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._in, self._out = self._proc.stdin.fileno(), self._proc.stdout.fileno()
        os.set_blocking(self._in, False)
        os.set_blocking(self._out, False)
        self._pending = b""
        self._lines: deque[str] = deque()

    def ring(self) -> None:
        with contextlib.suppress(OSError):  # a full pipe already says "wake up"; a closed one: no reader
            os.write(self._in, b"\0")

    def send(self, message: object) -> None:
        """One pickled message; waits while the helper reads (messages are rare: a new tag map)."""
        data = pickle.dumps(message)
        view = memoryview(struct.pack("<I", len(data)) + data)
        while view:
            select.select([], [self._in], [], 1.0)
            try:
                view = view[os.write(self._in, view) :]
            except BlockingIOError:
                continue
            except BrokenPipeError:
                return  # the helper has ended; `alive` tells

    def lines(self) -> list[str]:
        """The complete lines the helper has written since the last call (never waits)."""
        self._read()
        done = list(self._lines)
        self._lines.clear()
        return done

    def line(self, timeout_s: float) -> str:
        """The next line, waiting up to timeout_s; RuntimeError naming the helper if none comes."""
        deadline = time.monotonic() + timeout_s
        while True:
            self._read()
            if self._lines:
                return self._lines.popleft()
            if not self.alive:
                raise RuntimeError(f"{self.what}: the helper process ended at start")
            if time.monotonic() > deadline:
                raise RuntimeError(f"{self.what}: the helper process did not start in {timeout_s:g} s")
            select.select([self._out], [], [], 0.05)

    def _read(self) -> None:
        try:
            while chunk := os.read(self._out, 65536):
                self._pending += chunk
        except BlockingIOError:
            pass
        *done, self._pending = self._pending.split(b"\n")
        self._lines.extend(line.decode() for line in done)

    @property
    def alive(self) -> bool:
        return self._proc.poll() is None

    def close(self, timeout_s: float) -> None:
        """Close its stdin (the helper finishes), wait, and kill it if it does not."""
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.close()
        try:
            self._proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._proc.stdout.close()


def start_helper(
    module: str, what: str, sizes: list[int], config: Callable[[int], object]
) -> tuple[Helper, Segment, str]:
    """Shared memory of `sizes`, then `python -m module` given `config(fd of the memory)`; returns
    once the helper has written its first line (its answer to starting), which it also returns.
    RuntimeError naming `what` if it does not answer, with nothing left open."""
    segment = Segment(sizes)
    try:
        helper = Helper(module, config(segment.fd), what, segment)
        try:
            return helper, segment, helper.line(HELPER_START_S)
        except RuntimeError:
            helper.close(1.0)
            raise
    except BaseException:
        segment.close()
        raise


# ---- the helper's side ---------------------------------------------------------------------------


def helper_config() -> object:
    """The helper's config, read at its start. The helper ignores SIGINT from here on: Ctrl-C at a
    terminal reaches the whole process group, and the runtime ends its helpers itself (it closes
    their stdin) after writing the safe outputs through them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return pickle.loads(base64.b64decode(sys.argv[1]))


def say(line: str) -> None:
    os.write(1, line.encode() + b"\n")


def wait(timeout_s: float) -> bool:
    """Wait for a wake-up or the timeout; False once the runtime has closed the pipe (or died)."""
    if select.select([0], [], [], timeout_s)[0]:
        return bool(os.read(0, 4096))
    return True


def messages() -> Iterator[object]:
    """The runtime's pickled messages on stdin, until it closes the pipe (blocking reads)."""
    stream = os.fdopen(0, "rb", buffering=0)
    while header := _read_exactly(stream, 4):
        data = _read_exactly(stream, struct.unpack("<I", header)[0])
        if data is None:
            return
        yield pickle.loads(data)


def _read_exactly(stream, n: int) -> bytes | None:
    data = b""
    while len(data) < n:
        chunk = stream.read(n - len(data))
        if not chunk:
            return None
        data += chunk
    return data
