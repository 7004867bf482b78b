"""Open a python-can bus from a parameter dictionary, with a bounded retry.

Nodes started by roslaunch may come up before the bus (the loopback broker, or
``can0`` while the USB adapter enumerates), so :func:`open_bus` retries for a
bounded time and then raises :class:`DriverInitError` naming the interface and
channel. The parameters are python-can's own: ``interface``, ``channel``,
``bitrate`` and any other keyword of that interface (``host``, ``port`` for
``socketcand``). ``ignore_config`` is always set, so that a stray
``~/.canrc`` never changes which bus a robot opens. For ``socketcand``,
``tcp_tune`` defaults to true: without TCP_NODELAY, Nagle's algorithm holds
back-to-back frames for the peer's 40 ms delayed ACK.
"""
from __future__ import annotations

import logging
import socket
import time
from typing import Any, Mapping

import can

from ..errors import DriverInitError

_LOG = logging.getLogger(__name__)

#: Defaults: wait up to this long for the bus, trying every ``retry_period_s``.
OPEN_TIMEOUT_S = 10.0
RETRY_PERIOD_S = 0.2


def open_bus(params: Mapping[str, Any], timeout_s: float = OPEN_TIMEOUT_S,
             retry_period_s: float = RETRY_PERIOD_S) -> can.BusABC:
    """Open the bus described by ``params``, retrying until ``timeout_s``.

    Args:
        params: ``interface`` (required), ``channel``, ``bitrate`` and any other
            keyword of the python-can interface.
        timeout_s: total time to keep trying [s]; 0 tries once.
        retry_period_s: pause between attempts [s].

    Returns:
        The open bus; the caller shuts it down.

    Raises:
        DriverInitError: no ``interface``, an unknown interface, or the bus did
            not appear within ``timeout_s`` (the message names the channel and
            the last error).
    """
    kwargs = dict(params)
    if kwargs.get("interface") == "socketcand":
        kwargs.setdefault("tcp_tune", True)
    if "interface" not in kwargs:
        raise DriverInitError(f"bus parameters {sorted(kwargs)} lack 'interface'")
    label = describe(kwargs)
    deadline = time.monotonic() + max(0.0, timeout_s)
    attempt = 0
    while True:
        attempt += 1
        try:
            return _open_once(kwargs)
        except (NotImplementedError, ImportError) as err:  # includes CanInterfaceNotImplementedError
            raise DriverInitError(f"{label}: interface not available: {err}") from err
        except (can.CanError, OSError, ValueError) as err:
            if time.monotonic() + retry_period_s > deadline:
                raise DriverInitError(
                    f"{label}: did not appear within {timeout_s:g} s ({attempt} attempts): {err}"
                ) from err
            _LOG.info("%s: not there yet (%s), retrying", label, err)
            time.sleep(retry_period_s)


def describe(params: Mapping[str, Any]) -> str:
    """A short name of the bus for messages, e.g. ``socketcand robot_0@127.0.0.1:29536``."""
    text = f"{params.get('interface')} {params.get('channel', '(default channel)')}"
    if "host" in params:
        text += f"@{params['host']}:{params.get('port')}"
    return text


def _open_once(kwargs: dict) -> can.BusABC:
    if kwargs["interface"] == "socketcand":
        # python-can's socketcand client spins on connect() for 10 s without
        # sleeping when the server is absent; probe first so our retry owns the wait.
        _probe_tcp(kwargs.get("host"), kwargs.get("port"))
        # It also warns "Got incomplete message" whenever TCP splits a frame across
        # two reads, which is normal under load and reassembled; keep real errors only.
        logging.getLogger("can.interfaces.socketcand.socketcand").setLevel(logging.ERROR)
    return can.Bus(ignore_config=True, **kwargs)


def _probe_tcp(host: Any, port: Any) -> None:
    if host is None or port is None:
        raise ValueError("socketcand needs 'host' and 'port'")
    with socket.create_connection((str(host), int(port)), timeout=1.0):
        pass
