"""A little-endian CDR (XCDR1, what rmw_fastrtps publishes) writer for messages the node
serialises itself (markers, PredictedObjects): one bytearray, alignment relative to the end of
the 4-byte encapsulation header. Message-free: callers pack the fields in definition order."""

from __future__ import annotations

import struct


class CdrWriter:
    """``buf`` starts with the little-endian CDR encapsulation header."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(b"\x00\x01\x00\x00")

    def align(self, n: int) -> None:
        """Pad with zeros to a multiple of ``n`` bytes after the header."""
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += bytes(pad)

    def pack(self, align: int, fmt: str, *values) -> None:
        """Align to ``align`` bytes, then ``struct.pack("<" + fmt, *values)``."""
        self.align(align)
        self.buf += struct.pack("<" + fmt, *values)

    def u32(self, v: int) -> None:
        self.pack(4, "I", v)

    def string(self, text: str) -> None:
        """A CDR string: length (with the NUL), UTF-8 bytes, NUL."""
        self.string_bytes(text.encode() + b"\x00")

    def string_bytes(self, encoded: bytes) -> None:
        """A CDR string from ``encoded``: the UTF-8 bytes already followed by one NUL."""
        self.pack(4, "I", len(encoded))
        self.buf += encoded
