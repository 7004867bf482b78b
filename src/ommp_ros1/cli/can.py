"""``can encode NAME key=value ...`` and ``can decode [FILE]``: AgileX CAN V2 frames by hand.

``encode`` prints one frame in cansend form (``111#01F400FA00000000``); ``decode``
reads candump lines and prints one JSON object per frame, fields in SI units.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
from typing import Callable, Dict, Iterable, List, Optional, Tuple

from ..can import codec
from ..can import frames as f
from ..errors import CodecError

HELP = "encode or decode AgileX CAN protocol V2 frames (cansend / candump text)"


def _flag(text: str) -> bool:
    words = {"1": True, "0": False, "true": True, "false": False, "on": True, "off": False}
    if text.lower() not in words:
        raise ValueError(f"{text!r} is not 0/1/true/false")
    return words[text.lower()]


def _int(text: str) -> int:
    return int(text, 0)  # decimal, or 0x.. hex


# name -> (message type, [(key, parser, default or None if required)])
_ENCODABLE: Dict[str, Tuple[type, List[Tuple[str, Callable, Optional[object]]]]] = {
    "motion_command": (f.MotionCommand, [("linear", float, None), ("angular", float, None),
                                         ("lateral", float, 0.0), ("steering", float, 0.0)]),
    "control_mode": (f.ControlModeCommand, [("mode", _int, None)]),
    "light_command": (f.LightCommand, [("enable", _flag, None), ("front_mode", _int, None),
                                       ("front_custom", _int, None), ("rear_mode", _int, None),
                                       ("rear_custom", _int, None)]),
    "brake": (f.BrakeCommand, [("mode", _int, None)]),
    "fault_clear": (f.FaultClear, [("code", _int, None)]),
}

# candump -L "(stamp) iface ID#DATA", "iface ID#DATA" or a bare cansend "ID#DATA".
_LINE = re.compile(r"^\s*(?:\((?P<stamp>[0-9.]+)\)\s+)?(?:(?P<iface>[^\s#()]+)\s+)?"
                   r"(?P<id>[0-9A-Fa-f]{1,8})#(?P<data>[0-9A-Fa-f.]*)\s*$")
# candump's default form: "[(stamp)] iface  ID   [DLC]  B0 B1 ...".
_SPACED = re.compile(r"^\s*(?:\((?P<stamp>[0-9.]+)\)\s+)?(?P<iface>[^\s#()]+)\s+"
                     r"(?P<id>[0-9A-Fa-f]{1,8})\s+\[(?P<dlc>\d)\]\s*(?P<data>(?:[0-9A-Fa-f]{2}\s*)*)$")


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``encode`` and ``decode`` sub-commands."""
    sub = parser.add_subparsers(dest="can_command", metavar="COMMAND")
    sub.required = True
    enc = sub.add_parser("encode", help="print one frame as ID#DATA",
                         description="Names and keys: " + "; ".join(
                             f"{name} " + " ".join(f"{k}=" if d is None else f"[{k}=]"
                                                   for k, _, d in keys)
                             for name, (_, keys) in _ENCODABLE.items()))
    enc.add_argument("name", choices=sorted(_ENCODABLE), help="message name")
    enc.add_argument("pairs", nargs="*", metavar="key=value", help="field values (SI units)")
    dec = sub.add_parser("decode", help="decode candump lines to JSON, one object per frame")
    dec.add_argument("file", nargs="?", default="-", help="candump text (default: standard input)")
    dec.add_argument("--stamps", action="store_true",
                     help="also print the line's timestamp and interface when it has them")


def run(args: argparse.Namespace) -> int:
    """Run ``encode`` or ``decode``; return the exit status."""
    if args.can_command == "encode":
        frame = codec.encode(build_message(args.name, args.pairs))
        print(format_frame(frame))
        return 0
    return _decode_file(args.file, args.stamps)


def format_frame(frame: f.Frame) -> str:
    """cansend text of a frame: 3 upper-case hex digits, '#', upper-case hex data."""
    return f"{frame.arbitration_id:03X}#{frame.data.hex().upper()}"


def build_message(name: str, pairs: Iterable[str]):
    """The message ``name`` from ``key=value`` strings.

    Raises:
        CodecError: unknown name or key, a missing key, a repeated key or a bad value.
    """
    if name not in _ENCODABLE:
        raise CodecError(f"can encode: unknown message {name!r}; valid: {', '.join(sorted(_ENCODABLE))}")
    cls, keys = _ENCODABLE[name]
    parsers = {key: parse for key, parse, _ in keys}
    given: Dict[str, object] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or key not in parsers:
            raise CodecError(f"can encode {name}: bad argument {pair!r}; keys: {', '.join(parsers)}")
        if key in given:
            raise CodecError(f"can encode {name}: key {key} given twice")
        try:
            given[key] = parsers[key](text)
        except ValueError as err:
            raise CodecError(f"can encode {name}: {key}={text!r} is not a valid value: {err}") from err
    missing = [key for key, _, default in keys if default is None and key not in given]
    if missing:
        raise CodecError(f"can encode {name}: missing {', '.join(k + '=' for k in missing)}")
    return cls(**{key: given.get(key, default) for key, _, default in keys})


def parse_line(line: str) -> Tuple[Optional[float], Optional[str], int, bytes]:
    """``(timestamp, interface, id, data)`` of one candump/cansend line.

    Accepts ``(TIME) IFACE ID#DATA`` (candump -L), ``IFACE ID#DATA``, ``ID#DATA``
    (cansend) and candump's default ``[(TIME)] IFACE ID [DLC] B0 B1 ...``.

    Raises:
        ValueError: the line is in none of these forms.
    """
    match = _LINE.match(line) or _SPACED.match(line)
    if match is None:
        raise ValueError("not a candump line: expected [(TIME)] [IFACE] ID#DATA")
    hexdata = re.sub(r"[.\s]", "", match.group("data"))
    if match.re is _SPACED and len(hexdata) != 2 * int(match.group("dlc")):
        raise ValueError(f"[{match.group('dlc')}] does not match {len(hexdata) // 2} data bytes")
    if len(hexdata) % 2:
        raise ValueError(f"odd number of hex digits in data {match.group('data')!r}")
    stamp = match.group("stamp")
    return (float(stamp) if stamp else None, match.group("iface"),
            int(match.group("id"), 16), bytes.fromhex(hexdata))


def frame_json(arbitration_id: int, data: bytes) -> dict:
    """The JSON object of one frame: id (decimal), message name, fields in SI units.

    Raises:
        CodecError: a known id with too few (or more than 8) data bytes.
    """
    try:
        msg = codec.decode(arbitration_id, data)
    except CodecError:
        if arbitration_id in codec.known_ids():
            raise
        return {"id": arbitration_id, "message": "unknown", "data": data.hex().upper()}
    fields = dataclasses.asdict(msg)
    fields.pop("count", None)  # the rolling counter is not part of the reading
    return {"id": arbitration_id, "message": codec.message_name(msg), **fields}


def _decode_lines(lines: Iterable[str], stamps: bool, out, err) -> int:
    """Print one JSON object per frame; return the number of bad lines."""
    bad = 0
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            stamp, iface, ident, data = parse_line(line)
            obj = frame_json(ident, data)
        except (ValueError, CodecError) as error:
            bad += 1
            print(f"line {number}: {error}: {line.strip()!r}", file=err)
            continue
        if stamps:
            obj.update({k: v for k, v in (("timestamp", stamp), ("interface", iface)) if v is not None})
        print(json.dumps(obj), file=out)
    return bad


def _decode_file(path: str, stamps: bool) -> int:
    if path == "-":
        bad = _decode_lines(sys.stdin, stamps, sys.stdout, sys.stderr)
    else:
        try:
            with open(path, encoding="utf-8", errors="replace") as stream:
                bad = _decode_lines(stream, stamps, sys.stdout, sys.stderr)
        except OSError as error:
            print(f"error: cannot read {path}: {error.strerror}", file=sys.stderr)
            return 2
    return 1 if bad else 0
