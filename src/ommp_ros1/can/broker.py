"""A loopback CAN bus for machines without SocketCAN: a socketcand-protocol broker.

python-can's ``socketcand`` interface talks to this server exactly as it would
to the socketcand daemon in front of a real ``can0``; the broker forwards every
frame a client sends to the other clients that opened the same channel. One
channel per robot, as on real robots (``shared/can_bus_options.md``: this shape
carried 33 clients at 6,400 frames/s without loss). It binds 127.0.0.1 only.

Protocol subset (socketcand rawmode, ASCII over TCP):
server ``< hi >``; client ``< open CHANNEL >`` -> ``< ok >``; client
``< rawmode >`` -> ``< ok >``; then client ``< send ID DLC b0 b1 ... >`` and
server ``< frame ID SECONDS.MICROS HEXDATA >``.

Quirks of the python-can client that shape the server:

* it reads each ``< ok >`` with one bare ``recv``, so frames start flowing to a
  client only ``RAWMODE_SETTLE_S`` after its rawmode ``< ok >`` (never glued to it);
* it raises on a malformed ``< error >`` line, so malformed sends are dropped and
  counted, never answered;
* there is no own-message echo, as on socketcand.

A client that stops reading has frames dropped once its queue (a
``KERNEL_SEND_BUFFER`` socket buffer, then ``MAX_BUFFERED_BYTES`` in the broker)
is full, like a full CAN controller queue, so one stuck node cannot stall the
others or grow the broker without bound. Run it with ``python -m ommp_ros1.can.broker``.
"""
from __future__ import annotations

import argparse
import asyncio
import logging
import socket
import threading
import time
from collections import Counter
from typing import Dict, List, Optional, Sequence, Set

_LOG = logging.getLogger(__name__)

HOST = "127.0.0.1"  # never anything else: the virtual bus must not leave the machine
DEFAULT_PORT = 29536  # socketcand's port
RAWMODE_SETTLE_S = 0.05
MAX_BUFFERED_BYTES = 256 * 1024
KERNEL_SEND_BUFFER = 64 * 1024
_MAX_TOKEN = 512


def client_params(port: int = DEFAULT_PORT, channel: Optional[str] = None) -> dict:
    """python-can keywords of a client of the broker on ``port`` (and ``channel``, if given)."""
    params = {"interface": "socketcand", "host": HOST, "port": int(port)}
    if channel is not None:
        params["channel"] = channel
    return params


class _Client(asyncio.Protocol):
    """One TCP connection: handshake, then frames in and out of one channel."""

    def __init__(self, broker: "Broker") -> None:
        self._broker = broker
        self._buffer = b""
        self.transport: Optional[asyncio.Transport] = None
        self.channel: Optional[str] = None
        self.active_from = float("inf")  # loop time from which frames are delivered

    def connection_made(self, transport) -> None:  # noqa: D102 (asyncio API)
        self.transport = transport
        sock = transport.get_extra_info("socket")
        if sock is not None:  # a small kernel queue, so that a stuck reader reaches the drop policy
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, KERNEL_SEND_BUFFER)
        self._broker.connected.add(self)
        transport.write(b"< hi >")

    def connection_lost(self, exc) -> None:  # noqa: D102
        self._broker.connected.discard(self)
        self._broker.leave(self)

    def data_received(self, data: bytes) -> None:  # noqa: D102
        self._buffer += data
        try:
            self._consume()
        finally:
            self._broker.flush()  # one write per receiver for all the frames of this chunk

    def _consume(self) -> None:
        while True:
            end = self._buffer.find(b">")
            if end < 0:
                if len(self._buffer) > _MAX_TOKEN:  # garbage without '>': drop it
                    self._broker.stats["malformed"] += 1
                    self._buffer = b""
                return
            token, self._buffer = self._buffer[:end], self._buffer[end + 1:]
            start = token.find(b"<")
            if start >= 0:
                self._command(token[start + 1:].split())

    def _command(self, words: List[bytes]) -> None:
        if not words:
            return
        verb = words[0]
        if verb == b"send" and self.channel is not None:
            self._broker.forward(self, words[1:])
        elif verb == b"open" and len(words) == 2 and self.channel is None:
            self._open(words[1].decode("ascii", "replace"))
        elif verb == b"rawmode" and self.channel is not None:
            self.transport.write(b"< ok >")
            loop = asyncio.get_running_loop()
            self.active_from = loop.time() + RAWMODE_SETTLE_S
        else:
            self._broker.stats["malformed"] += 1

    def _open(self, channel: str) -> None:
        if not self._broker.allows(channel):
            _LOG.warning("client asked for unknown channel %r", channel)
            self.transport.write(b"< error could not open bus >")
            self.transport.close()
            return
        self.channel = channel
        self._broker.join(self)
        self.transport.write(b"< ok >")


class Broker:
    """The asyncio server; use :class:`BrokerThread` or :func:`main` to run it.

    Args:
        port: TCP port on 127.0.0.1 (0 = pick a free one; see :attr:`port`).
        channels: the channel names clients may open; None = any name.
    """

    def __init__(self, port: int = DEFAULT_PORT, channels: Optional[Sequence[str]] = None) -> None:
        self._requested_port = port
        self._allowed: Optional[Set[str]] = None if channels is None else set(channels)
        self._members: Dict[str, List[_Client]] = {}
        self._pending: Dict[_Client, List[bytes]] = {}
        self._server: Optional[asyncio.AbstractServer] = None
        self.connected: Set[_Client] = set()
        self.stats: Counter = Counter()

    @property
    def port(self) -> int:
        """The bound port (valid once :meth:`start` returned)."""
        if self._server is None:
            raise RuntimeError("broker not started")
        return self._server.sockets[0].getsockname()[1]

    async def start(self) -> None:
        """Bind 127.0.0.1 and start accepting clients."""
        loop = asyncio.get_running_loop()
        self._server = await loop.create_server(lambda: _Client(self), HOST, self._requested_port)

    async def stop(self) -> None:
        """Close the listening socket and every client connection."""
        if self._server is not None:
            self._server.close()
            for client in list(self.connected):
                client.transport.close()
            await self._server.wait_closed()
            await asyncio.sleep(0)  # let connection_lost run for the closed transports

    def allows(self, channel: str) -> bool:
        """Whether a client may open ``channel``."""
        return self._allowed is None or channel in self._allowed

    def join(self, client: _Client) -> None:
        """Add ``client`` to its channel."""
        self._members.setdefault(client.channel, []).append(client)

    def leave(self, client: _Client) -> None:
        """Remove ``client`` from its channel (connection closed)."""
        members = self._members.get(client.channel, [])
        if client in members:
            members.remove(client)

    def clients(self, channel: str) -> int:
        """Number of clients on ``channel``."""
        return len(self._members.get(channel, []))

    def forward(self, sender: _Client, words: List[bytes]) -> None:
        """Queue one ``send`` (words after the verb) for the channel's other clients (see flush)."""
        line = _frame_line(words)
        if line is None:
            self.stats["malformed"] += 1
            return
        self.stats["frames"] += 1
        now = asyncio.get_running_loop().time()
        for client in self._members.get(sender.channel, ()):
            if client is sender or now < client.active_from or client.transport.is_closing():
                continue
            if client.transport.get_write_buffer_size() > MAX_BUFFERED_BYTES:
                self.stats["dropped"] += 1
                continue
            self._pending.setdefault(client, []).append(line)

    def flush(self) -> None:
        """Write the queued frames, one write per client: a sender's chunk often holds several
        frames (a base sends six per 20 ms), and a write per frame cost a syscall each."""
        pending, self._pending = self._pending, {}
        for client, lines in pending.items():
            if not client.transport.is_closing():
                client.transport.write(b"".join(lines))


def _frame_line(words: List[bytes]) -> Optional[bytes]:
    """``ID DLC b0 ..`` -> ``< frame ID TIME HEX >``, or None if malformed."""
    if len(words) < 2:
        return None
    try:
        ident = int(words[0], 16)
        dlc = int(words[1], 16)
        data = bytes(int(b, 16) for b in words[2:])
    except ValueError:
        return None
    extended = len(words[0]) > 3
    if dlc != len(data) or dlc > 8 or ident > (0x1FFFFFFF if extended else 0x7FF):
        return None
    ident_text = f"{ident:08X}" if extended else f"{ident:03X}"
    return f"< frame {ident_text} {time.time():.6f} {data.hex().upper()} >".encode("ascii")


class BrokerThread:
    """A :class:`Broker` on its own event-loop thread (for nodes, tests, benchmarks).

    Use as a context manager or call :meth:`close`. ``port=0`` picks a free port.
    """

    def __init__(self, port: int = 0, channels: Optional[Sequence[str]] = None) -> None:
        self.broker = Broker(port, channels)
        self._loop = asyncio.new_event_loop()
        started = threading.Event()
        self._error: Optional[BaseException] = None
        self._thread = threading.Thread(target=self._run, args=(started,), name="can-broker", daemon=True)
        self._thread.start()
        started.wait()
        if self._error is not None:
            self._thread.join()
            self._loop.close()
            raise self._error

    @property
    def port(self) -> int:
        """The bound TCP port on 127.0.0.1."""
        return self.broker.port

    def bus_params(self, channel: str) -> dict:
        """python-can parameters of a client on ``channel`` of this broker."""
        return client_params(self.port, channel)

    def _run(self, started: threading.Event) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self.broker.start())
        except OSError as err:
            self._error = err
            started.set()
            return
        started.set()
        self._loop.run_forever()
        self._loop.run_until_complete(self.broker.stop())

    def close(self) -> None:
        """Stop the server and join its thread."""
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join()
        if not self._loop.is_closed():
            self._loop.close()

    def __enter__(self) -> "BrokerThread":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m ommp_ros1.can.broker [--port N] [--channels a,b]``: serve until killed."""
    parser = argparse.ArgumentParser(prog="python -m ommp_ros1.can.broker", description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help="TCP port on 127.0.0.1")
    parser.add_argument("--channels", default="", help="comma-separated channel names (default: any)")
    args = parser.parse_args(argv)
    channels = [c for c in args.channels.split(",") if c] or None
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    broker = Broker(args.port, channels)

    async def serve() -> None:
        await broker.start()
        _LOG.info("socketcand broker on %s:%d", HOST, broker.port)
        try:
            await asyncio.Event().wait()
        finally:
            await broker.stop()

    try:
        asyncio.run(serve())
    except KeyboardInterrupt:
        pass
    except OSError as err:
        _LOG.error("cannot serve on %s:%d: %s", HOST, args.port, err)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
