"""The grader's side of the pipes to a submission's process: framing, replies and printed output.

Every message is a 4-byte big-endian length and that many bytes of UTF-8 JSON (``_child.py``
speaks the same). Requests go down one pipe, replies come up another, and whatever the
submission prints arrives on a third, drained separately so that it can never pass for a reply.
A reply must answer the request just sent: bytes waiting on the reply pipe before a request is
written, a reply with another id, or a second reply are all refused (:class:`ProtocolBroken`),
whatever the timing.
"""

from __future__ import annotations

import json
import os
import select
import struct
import subprocess
import time
from typing import Any

from .limits import mib

__all__ = ["HEADER", "Channel", "ChildDied", "ProtocolBroken", "OutputLimit", "encode"]

HEADER = struct.Struct(">I")
TAIL_BYTES = 4096
CALL_TAIL_BYTES = 2048


class ChildDied(Exception):
    """The submission's process closed its end or exited."""


class ProtocolBroken(Exception):
    """The submission's process sent something that is not the reply to the request."""


class OutputLimit(Exception):
    """The submission printed more than it may."""


def _numpy_plain(value: Any) -> Any:
    """What json cannot write itself: numpy values as numbers and lists."""
    if hasattr(value, "tolist") and getattr(type(value), "__module__", "").startswith("numpy"):
        return value.tolist()
    raise TypeError(f"cannot send {type(value).__name__} to a submission; use numbers, lists and dicts")


def encode(message: dict[str, Any]) -> bytes:
    body = json.dumps(message, separators=(",", ":"), allow_nan=True, default=_numpy_plain).encode()
    return HEADER.pack(len(body)) + body


class Channel:
    """The three pipes to one running child (requests, replies, output) and what came out of them."""

    def __init__(self, proc: subprocess.Popen[bytes], req_w: int, rep_r: int, out_r: int,
                 message_bytes: int, output_bytes: int, output: "Output") -> None:
        self.proc = proc
        self.req, self.rep, self.out = req_w, rep_r, out_r
        self.message_bytes = message_bytes
        self.output_bytes = output_bytes
        self.output = output
        for fd in (req_w, rep_r, out_r):
            os.set_blocking(fd, False)
        self.poll = select.poll()
        self.poll.register(rep_r, select.POLLIN)
        self.poll.register(out_r, select.POLLIN)
        self.rbuf = bytearray()
        self.closed = False

    # -- one request, one reply
    def _send_some(self, pending: memoryview) -> memoryview:
        """Write what the request pipe takes now; the rest of ``pending`` is returned."""
        try:
            return pending[os.write(self.req, pending):]
        except BlockingIOError:
            return pending
        except OSError:
            raise ChildDied(self.wait_dead()) from None

    def roundtrip(self, data: bytes, seq: int | None, deadline: float) -> dict | None:
        """Send ``data`` and wait for the reply to ``seq`` (None: the start-up message).

        Returns the reply, None on timeout; raises ChildDied, ProtocolBroken or OutputLimit.
        """
        if seq is not None:
            self._refuse_early_reply()
        registered_out = False
        pending = self._send_some(memoryview(data))
        if pending:
            self.poll.register(self.req, select.POLLOUT)
            registered_out = True
        try:
            while True:
                msg = self._parse_reply(seq)
                if msg is not None:
                    return msg
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                events = self.poll.poll(min(left, 0.25) * 1000.0)
                if not events:
                    if self.proc.poll() is not None:
                        self._drain_reply()
                        msg = self._parse_reply(seq)
                        if msg is not None:
                            return msg
                        raise ChildDied(self.wait_dead())
                    continue
                for fd, ev in events:
                    if fd == self.out:
                        self.drain_output()
                    elif fd == self.rep:
                        if not self._drain_reply():
                            msg = self._parse_reply(seq)
                            if msg is not None:
                                return msg
                            raise ChildDied(self.wait_dead())
                    elif fd == self.req:
                        if ev & (select.POLLERR | select.POLLHUP):
                            raise ChildDied(self.wait_dead())
                        pending = self._send_some(pending)
                        if not pending:
                            self.poll.unregister(self.req)
                            registered_out = False
        finally:
            if registered_out:
                try:
                    self.poll.unregister(self.req)
                except (KeyError, ValueError):
                    pass

    def _refuse_early_reply(self) -> None:
        """Anything on the reply pipe before the request is written was not asked for."""
        self._drain_reply()
        if self.rbuf:
            raise ProtocolBroken("the submission's process sent a reply before it was asked for "
                                 "(the protocol pipe was tampered with)")

    def _drain_reply(self) -> bool:
        """Read what the reply pipe holds; False at end of file."""
        cap = self.message_bytes + HEADER.size
        while True:
            try:
                chunk = os.read(self.rep, 1 << 20)
            except BlockingIOError:
                return True
            except OSError:
                return False
            if not chunk:
                return False
            self.rbuf += chunk
            if len(self.rbuf) >= HEADER.size:
                (n,) = HEADER.unpack_from(self.rbuf)
                if n > self.message_bytes:
                    raise ProtocolBroken(f"the submission's process sent a message of {n} bytes, over "
                                         f"the {mib(self.message_bytes)} limit")
            if len(self.rbuf) > 2 * cap:
                raise ProtocolBroken("the submission's process flooded the reply pipe")

    def _parse_reply(self, seq: int | None) -> dict | None:
        buf = self.rbuf
        if len(buf) < HEADER.size:
            return None
        (n,) = HEADER.unpack_from(buf)
        if n > self.message_bytes:
            raise ProtocolBroken(f"the submission's process sent a message of {n} bytes, over the "
                                 f"{mib(self.message_bytes)} limit")
        if len(buf) < HEADER.size + n:
            return None
        body = bytes(buf[HEADER.size:HEADER.size + n])
        del buf[:HEADER.size + n]
        try:
            msg = json.loads(body.decode("utf-8"))
        except (ValueError, RecursionError, UnicodeDecodeError):
            raise ProtocolBroken("the submission's process sent a malformed message") from None
        if not isinstance(msg, dict):
            raise ProtocolBroken("the submission's process sent a malformed message")
        if seq is not None and msg.get("id") != seq:
            raise ProtocolBroken("the submission's process sent a reply that does not belong to this "
                                 "call (the protocol pipe was tampered with)")
        if buf:
            raise ProtocolBroken("the submission's process sent more than one reply")
        return msg

    # -- printed output
    def drain_output(self, limit_bytes: int = 4 << 20) -> None:
        got = 0
        while got < limit_bytes:
            try:
                chunk = os.read(self.out, 1 << 16)
            except (BlockingIOError, OSError):
                break
            if not chunk:
                try:
                    self.poll.unregister(self.out)
                except (KeyError, ValueError):
                    pass
                break
            got += len(chunk)
            self.output.add(chunk)
            if self.output.total > self.output_bytes:
                raise OutputLimit()

    def wait_dead(self) -> str:
        """The process closed its pipe or exited: collect its exit status (description)."""
        try:
            self.proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            return "closed its connection to the grader"
        try:
            self.drain_output()
        except OutputLimit:
            pass
        return "exited"

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self.drain_output()
        except (OutputLimit, OSError):
            pass
        for fd in (self.req, self.rep, self.out):
            try:
                os.close(fd)
            except OSError:
                pass


class Output:
    """Everything a submission printed, over all its processes: the total and the last 4 KB."""

    def __init__(self) -> None:
        self.total = 0
        self.tail = bytearray()

    def add(self, chunk: bytes) -> None:
        self.total += len(chunk)
        self.tail += chunk
        if len(self.tail) > TAIL_BYTES:
            del self.tail[:-TAIL_BYTES]

    def since(self, start: int) -> str:
        """What was printed since the total was ``start`` (at most the last 2 KB)."""
        n = min(self.total - start, len(self.tail), CALL_TAIL_BYTES)
        return bytes(self.tail[-n:]).decode("utf-8", "replace") if n > 0 else ""

    def text(self) -> str:
        return self.tail.decode("utf-8", "replace")
