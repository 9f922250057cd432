"""CDR bytes of ``visualization_msgs/msg/MarkerArray`` (ROS 2 Jazzy), written directly from numbers
(:mod:`coop_ros.cdr`).

The bytes ``rclpy.serialization.serialize_message`` makes of the message object (the same layout, zeros in
the alignment padding; a test compares them), at a small fraction of its cost: the scene's hundred markers per
sample would otherwise be a hundred nested Python message objects to build and convert. Only what the scene
uses is filled in; every other field of a marker (points, colours, texture, text, mesh) is empty and its
lifetime zero (forever).
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from typing import NamedTuple

from coop_ros.cdr import CDR_LE_HEADER, TIME, CdrWriter

_POSE_SCALE = struct.Struct('<10d')
_COLOR = struct.Struct('<4f')
_I32x3 = struct.Struct('<3i')
# after frame_locked: points[], colors[], texture_resource, texture (header stamp, frame_id, format, data[]),
# uv_coordinates[], text, mesh_resource, mesh_file (filename, data[]), mesh_use_embedded_materials: all empty


class MarkerFields(NamedTuple):
    """One marker: namespace, id, type and action (``visualization_msgs/Marker`` constants), pose (x, y, z, qw, qx,
    qy, qz), scale (m) and colour (r, g, b, a)."""

    ns: str
    id: int
    type: int
    action: int
    pose: Sequence[float]
    scale: Sequence[float]
    rgba: Sequence[float]


class _Writer(CdrWriter):
    def marker(self, stamp_ns: int, frame_id: str, m: MarkerFields) -> None:
        self.time(stamp_ns)
        self.string(frame_id)
        self.string(m.ns)
        self.align(4)
        self.buf += _I32x3.pack(m.id, m.type, m.action)
        self.align(8)
        p, s = m.pose, m.scale
        self.buf += _POSE_SCALE.pack(p[0], p[1], p[2], p[4], p[5], p[6], p[3], s[0], s[1], s[2])
        self.buf += _COLOR.pack(*m.rgba)            # after 80 bytes of doubles: 4-aligned already
        self.buf += TIME.pack(0, 0)                 # lifetime
        self.buf += b'\x00'                         # frame_locked
        self.buf += _EMPTY_TAIL[(len(self.buf) - len(CDR_LE_HEADER)) % 4]

    def empty_tail(self) -> None:
        """The fields after ``frame_locked``, all empty (at most 4-byte alignment: 4 variants by offset)."""
        self.u32(0)                                 # points
        self.u32(0)                                 # colors
        self.string('')                             # texture_resource
        self.time(0)                                # texture.header.stamp
        self.string('')                             # texture.header.frame_id
        self.string('')                             # texture.format
        self.u32(0)                                 # texture.data
        self.u32(0)                                 # uv_coordinates
        self.string('')                             # text
        self.string('')                             # mesh_resource
        self.string('')                             # mesh_file.filename
        self.u32(0)                                 # mesh_file.data
        self.buf += b'\x00'                         # mesh_use_embedded_materials


def _empty_tails() -> list[bytes]:
    tails = []
    for offset in range(4):
        w = _Writer()
        w.buf += b'\x00' * offset
        w.empty_tail()
        tails.append(bytes(w.buf[len(CDR_LE_HEADER) + offset:]))
    return tails


_EMPTY_TAIL = _empty_tails()


def marker_array_cdr(stamp_ns: int, frame_id: str, markers: Iterable[MarkerFields]) -> bytes:
    """The serialized MarkerArray of ``markers``, every header stamped ``stamp_ns`` in ``frame_id``."""
    markers = list(markers)
    w = _Writer()
    w.u32(len(markers))
    for m in markers:
        w.marker(int(stamp_ns), frame_id, m)
    return w.to_bytes()
