"""Classic little-endian CDR (ROS 2's serialization, encapsulation ``00 01 00 00``) read and written directly.

What ``rclpy.serialization`` does through Python message objects, for the few layouts the recorder handles on
every tick, at a small fraction of its cost: each primitive aligned to its size from the end of the 4-byte
encapsulation header, zeros in the padding; a string as uint32 length (with its terminating NUL) and bytes; a
sequence as uint32 count and items; a fixed-size array as its items. Tests check that rclpy reads what these
write back as the messages it would have serialized, at its lengths (rclpy leaves its own padding uninitialised,
so the bytes themselves can differ there).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

CDR_LE_HEADER = b'\x00\x01\x00\x00'
TIME = struct.Struct('<iI')
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_HEADER_BYTES = len(CDR_LE_HEADER)


def header_stamp_ns(data: bytes) -> int:
    """The header stamp (ns) of a serialized message whose first field is a ``std_msgs/Header``."""
    if data[:4] != CDR_LE_HEADER:
        raise ValueError('not a little-endian CDR message')
    sec, nanosec = TIME.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


class CdrWriter:
    """Appends CDR fields to ``buf`` (which starts with the encapsulation header)."""

    def __init__(self) -> None:
        self.buf = bytearray(CDR_LE_HEADER)

    def align(self, size: int) -> None:
        pad = -(len(self.buf) - _HEADER_BYTES) % size
        if pad:
            self.buf += b'\x00' * pad

    def u32(self, value: int) -> None:
        self.align(4)
        self.buf += _U32.pack(value)

    def string(self, text: str) -> None:
        data = text.encode('utf-8') + b'\x00'
        self.u32(len(data))
        self.buf += data

    def time(self, stamp_ns: int) -> None:
        self.align(4)
        self.buf += TIME.pack(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)

    def header(self, stamp_ns: int, frame_id: str) -> None:
        """A ``std_msgs/Header``."""
        self.time(stamp_ns)
        self.string(frame_id)

    def doubles(self, values: Sequence[float] | bytes) -> None:
        """A fixed-size float64 array (or a run of float64 fields): its items, 8-aligned; ``bytes`` are taken as the
        items' little-endian bytes."""
        raw = isinstance(values, (bytes, bytearray, memoryview))
        data = values if raw else struct.pack(f'<{len(values)}d', *values)
        if len(data):
            self.align(8)
            self.buf += data

    def double_sequence(self, values: Sequence[float] | bytes) -> None:
        """A ``float64[]``: the count, then the items (as :meth:`doubles`), 8-aligned even when there are none
        (as Fast-CDR writes it)."""
        n = len(values) // 8 if isinstance(values, (bytes, bytearray, memoryview)) else len(values)
        self.u32(n)
        self.align(8)
        self.doubles(values)

    def string_sequence(self, texts: Sequence[str]) -> None:
        self.u32(len(texts))
        for text in texts:
            self.string(text)

    def to_bytes(self) -> bytes:
        return bytes(self.buf)


class CdrReader:
    """Reads CDR fields in order from a serialized message."""

    def __init__(self, data: bytes):
        if data[:4] != CDR_LE_HEADER:
            raise ValueError('not a little-endian CDR message')
        self.data = memoryview(data)
        self.pos = _HEADER_BYTES

    def align(self, size: int) -> None:
        self.pos += -(self.pos - _HEADER_BYTES) % size

    def u32(self) -> int:
        self.align(4)
        (value,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return value

    def u64(self) -> int:
        self.align(8)
        (value,) = _U64.unpack_from(self.data, self.pos)
        self.pos += 8
        return value

    def string(self) -> str:
        n = self.u32()
        text = bytes(self.data[self.pos:self.pos + n - 1]).decode('utf-8')
        self.pos += n
        return text

    def time_ns(self) -> int:
        self.align(4)
        sec, nanosec = TIME.unpack_from(self.data, self.pos)
        self.pos += 8
        return sec * 1_000_000_000 + nanosec

    def header(self) -> tuple[int, str]:
        """A ``std_msgs/Header``: (stamp ns, frame id)."""
        return self.time_ns(), self.string()

    def doubles(self, n: int) -> bytes:
        """``n`` float64 items (a fixed-size array), as their little-endian bytes."""
        if n == 0:
            return b''
        self.align(8)
        out = bytes(self.data[self.pos:self.pos + 8 * n])
        if len(out) != 8 * n:
            raise ValueError('CDR message too short')
        self.pos += 8 * n
        return out

    def double_sequence(self) -> bytes:
        """A ``float64[]``, as the items' little-endian bytes."""
        n = self.u32()
        self.align(8)
        return self.doubles(n)
