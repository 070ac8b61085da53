"""The complete part of an .rrd file that was cut short (a killed run, a truncated copy).

rerun's reader refuses a file whose last message is incomplete, and so yields none of the
messages before it. The file is a 12-byte stream header and then messages, each a 16-byte header
(kind, payload length: little-endian u64) and its payload; the writer ends it with an End message
(kind 0) and a footer. `complete_prefix` finds where the last whole message ends, so that the
messages before it can be read back."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

STREAM_HEADER = 12  # bytes: b"RRF2", version, options
MESSAGE_HEADER = struct.Struct("<QQ")  # kind, payload length (bytes)
END = 0  # the message kind the writer closes a stream with
MAX_KIND = 255  # any larger kind is not a message header: the scan stops there


@dataclass(frozen=True)
class Prefix:
    """`end`: the byte where the last complete message ends; `finished`: the writer's End
    message was found (the file was closed, not cut)."""

    end: int
    finished: bool


def complete_prefix(path: str | Path) -> Prefix:
    """Where the complete messages of the .rrd at `path` end."""
    data = Path(path).read_bytes()
    offset = STREAM_HEADER
    while offset + MESSAGE_HEADER.size <= len(data):
        kind, length = MESSAGE_HEADER.unpack_from(data, offset)
        end = offset + MESSAGE_HEADER.size + length
        if kind > MAX_KIND or end > len(data):
            break
        if kind == END:
            return Prefix(end, True)
        offset = end
    return Prefix(min(offset, len(data)), False)
