"""MCAP recordings of ROS 2 topics: writer, sequential reader with salvage, schema generation.

ROS-free except where a message class is needed: ``import_message_class`` and ``read_messages``
import the generated Python message modules and ``rclpy.serialization`` lazily.

Files follow the MCAP ``ros2`` profile (what rosbag2 writes, what Foxglove and the ``mcap`` CLI
read): one ``ros2msg`` schema per type, named ``pkg/msg/Name``, whose text is the type's ``.msg``
file followed by every nested type's ``.msg`` file, each after a ``====...`` line and a
``MSG: pkg/Name`` line; ``cdr`` message encoding; zstd-compressed chunks. Message bytes are the CDR
bytes of ``rclpy.serialization.serialize_message`` (a raw subscription's payload), written as is.

Public API::

    normalize_type_name('geometry_msgs/Twist') -> 'geometry_msgs/msg/Twist'
    message_definition('coop_msgs/msg/FootstepPlan') -> str           # ros2msg schema text
    import_message_class('sensor_msgs/msg/JointState') -> type        # raises UnknownMessageType
    RecordingWriter(path, chunk_size_bytes=..., compression='zstd')   # context manager
        .add_topic(topic, type_name, qos=None) -> channel id
        .write(channel_id, data, log_time_ns, publish_time_ns=None); .topic(channel_id) -> str
        .attach(name, data, media_type, log_time_ns=0)                  # a file inside the recording
        .flush(); .close(); .message_counts
    iter_raw_messages(path, topics=None, salvage=False) -> Iterator[RawMessage]   # file order
    scan(path, topics=None) -> ScanResult   # whole-file check: counts, times, first error
    read_messages(path, topics=None, salvage=False) -> Iterator[(topic, log_time_ns, msg)]
    read_attachments(path, salvage=False) -> {name: bytes}
    McapReadError(path, offset, reason)     # 'FILE: MCAP read failed at byte offset N of M: ...'
"""

from __future__ import annotations

import importlib
import os
import re
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

from mcap.exceptions import EndOfFile, InvalidMagic, RecordLengthLimitExceeded
from mcap.records import Attachment, Channel, Chunk, DataEnd, Footer, Message, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

PROFILE = 'ros2'
LIBRARY = 'coop_ros.mcap_io'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
DEFAULT_CHUNK_SIZE_BYTES = 256 * 1024
SEPARATOR = '=' * 80

_BUILTIN_TYPES = frozenset(
    'bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring'.split()
)
_TYPE_RE = re.compile(r'^([A-Za-z_][A-Za-z0-9_]*)/(?:(msg|srv|action)/)?([A-Za-z_][A-Za-z0-9_]*)$')


class UnknownMessageType(LookupError):
    """A type string whose message class or .msg definition cannot be found."""


class McapReadError(Exception):
    """Reading an MCAP file failed at ``offset`` (bytes from the start of the file)."""

    def __init__(self, path: str, offset: int, reason: str, size: int | None = None) -> None:
        self.path, self.offset, self.reason, self.size = str(path), int(offset), reason, size
        of = f' of {size}' if size is not None else ''
        super().__init__(f'{self.path}: MCAP read failed at byte offset {self.offset}{of}: {reason}')


# --------------------------------------------------------------------------------------------
# type names and definitions


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``'pkg/msg/Name'`` or ``'pkg/Name'`` -> ``('pkg', 'msg', 'Name')``; ValueError otherwise."""
    match = _TYPE_RE.match(type_name.strip())
    if not match:
        raise ValueError(f'not a ROS message type name: {type_name!r} (expected pkg/msg/Name)')
    return match.group(1), match.group(2) or 'msg', match.group(3)


def normalize_type_name(type_name: str) -> str:
    """The ``pkg/msg/Name`` form used by the ROS graph, rosbag2 and MCAP schema names."""
    pkg, kind, name = split_type_name(type_name)
    return f'{pkg}/{kind}/{name}'


def import_message_class(type_name: str) -> type:
    """Import the generated Python class of ``type_name``; UnknownMessageType if unavailable."""
    try:
        pkg, kind, name = split_type_name(type_name)
        cls = getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ValueError, ImportError, AttributeError) as exc:
        raise UnknownMessageType(f'cannot import message type {type_name!r}: {exc}') from exc
    if not hasattr(cls, 'get_fields_and_field_types'):
        raise UnknownMessageType(f'{type_name!r} is not a ROS message class')
    return cls


def _share_dirs(pkg: str) -> list[str]:
    dirs: list[str] = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            dirs.append(get_package_share_directory(pkg))
        except (PackageNotFoundError, ValueError, LookupError):
            pass
    except ImportError:  # pragma: no cover - ament_index_python ships with rclpy
        pass
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidate = os.path.join(prefix, 'share', pkg)
            if os.path.isdir(candidate) and candidate not in dirs:
                dirs.append(candidate)
    return dirs


def _msg_file_text(pkg: str, name: str) -> str:
    for share in _share_dirs(pkg):
        path = os.path.join(share, 'msg', f'{name}.msg')
        if os.path.isfile(path):
            with open(path, encoding='utf-8') as f:
                return f.read()
    raise UnknownMessageType(
        f'no definition file msg/{name}.msg for package {pkg!r} under AMENT_PREFIX_PATH '
        '(is the package installed and the workspace sourced?)'
    )


def _strip_comment(line: str) -> str:
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in '"\'':
            quote = ch
        elif ch == '#':
            return line[:i]
    return line


def _field_dependencies(pkg: str, text: str) -> list[tuple[str, str]]:
    """Nested (package, Name) types referenced by the fields of one .msg text, in order."""
    deps: list[tuple[str, str]] = []
    for raw in text.splitlines():
        line = _strip_comment(raw).strip()
        if not line:
            continue
        base = line.split()[0]
        base = base.split('[', 1)[0].split('<=', 1)[0]
        if base in _BUILTIN_TYPES:
            continue
        if '/' in base:
            dep_pkg, _, dep_name = split_type_name(base)
        elif base == 'Header':
            dep_pkg, dep_name = 'std_msgs', 'Header'
        else:
            dep_pkg, dep_name = pkg, base
        if (dep_pkg, dep_name) not in deps:
            deps.append((dep_pkg, dep_name))
    return deps


def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` schema text of ``type_name``: its .msg and every nested .msg after it."""
    pkg, kind, name = split_type_name(type_name)
    if kind != 'msg':
        raise UnknownMessageType(f'{type_name!r}: only msg types are supported')
    main = _msg_file_text(pkg, name)
    order: list[tuple[str, str]] = []
    texts: dict[tuple[str, str], str] = {}
    stack = list(reversed(_field_dependencies(pkg, main)))
    while stack:
        dep = stack.pop()
        if dep in texts or dep == (pkg, name):
            continue
        texts[dep] = _msg_file_text(*dep)
        order.append(dep)
        stack.extend(reversed(_field_dependencies(dep[0], texts[dep])))
    parts = [main.rstrip('\n')]
    for dep in order:
        parts.append(f'{SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{texts[dep].rstrip(chr(10))}')
    return '\n'.join(parts) + '\n'


# --------------------------------------------------------------------------------------------
# writing


class RecordingWriter:
    """Appends serialized ROS 2 messages to a new MCAP file (``ros2`` profile, chunked, indexed).

    ``close()`` writes the summary section (statistics, chunk indexes); until then the file holds
    every finished chunk, so a crashed recording can still be salvaged (see ``iter_raw_messages``).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES,
        compression: str = 'zstd',
        metadata: dict[str, str] | None = None,
    ) -> None:
        kinds = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}
        if compression not in kinds:
            raise ValueError(f'compression must be one of {sorted(kinds)}, got {compression!r}')
        if chunk_size_bytes <= 0:
            raise ValueError(f'chunk_size_bytes must be > 0, got {chunk_size_bytes}')
        self.path = os.fspath(path)
        self._file = open(self.path, 'wb')  # closed in close()
        self._writer = Writer(self._file, chunk_size=chunk_size_bytes, compression=kinds[compression])
        self._writer.start(profile=PROFILE, library=LIBRARY)
        if metadata:
            self._writer.add_metadata('coop_sim', {str(k): str(v) for k, v in metadata.items()})
        self._schemas: dict[str, int] = {}
        self._channels: dict[int, str] = {}
        self.message_counts: dict[str, int] = {}
        self.closed = False

    def add_topic(
        self, topic: str, type_name: str, qos: dict[str, str] | None = None, definition: str | None = None
    ) -> int:
        """Register a channel for ``topic``; the schema comes from the installed .msg files unless given."""
        type_name = normalize_type_name(type_name)
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            text = definition if definition is not None else message_definition(type_name)
            schema_id = self._writer.register_schema(type_name, SCHEMA_ENCODING, text.encode('utf-8'))
            self._schemas[type_name] = schema_id
        channel_id = self._writer.register_channel(topic, MESSAGE_ENCODING, schema_id, dict(qos or {}))
        self._channels[channel_id] = topic
        self.message_counts.setdefault(topic, 0)
        return channel_id

    def attach(self, name: str, data: bytes, media_type: str = 'application/octet-stream',
               log_time_ns: int = 0) -> None:
        """A file inside the recording (an MCAP attachment record, outside the chunks), e.g. the run's scenario."""
        self._writer.add_attachment(create_time=0, log_time=int(log_time_ns), name=name, media_type=media_type,
                                    data=bytes(data))

    def write(self, channel_id: int, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append one message (CDR bytes) with its log time (ns)."""
        topic = self._channels[channel_id]
        count = self.message_counts[topic]
        publish = log_time_ns if publish_time_ns is None else publish_time_ns
        self._writer.add_message(channel_id, int(log_time_ns), data, int(publish), sequence=count)
        self.message_counts[topic] = count + 1

    def topic(self, channel_id: int) -> str:
        """The topic of a channel made by :meth:`add_topic`."""
        return self._channels[channel_id]

    def flush(self) -> None:
        """Finish the chunk in progress and push it to the file (bounds what a crash loses)."""
        if not self.closed:
            self._writer.flush()

    def close(self) -> None:
        """Write the summary section and close the file. Idempotent."""
        if self.closed:
            return
        self.closed = True
        try:
            self._writer.finish()
        finally:
            self._file.close()

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True)
class TopicInfo:
    """One channel of a recording."""

    topic: str
    type_name: str
    schema_text: str
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class RawMessage:
    """One recorded message, still CDR-serialized."""

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    channel_id: int


@dataclass
class ScanResult:
    """What a sequential pass over a file found; ``error`` is the first read failure, if any."""

    path: str
    size_bytes: int
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    message_counts: dict[str, int] = field(default_factory=dict)
    start_time_ns: int | None = None
    end_time_ns: int | None = None
    complete: bool = False
    error: McapReadError | None = None

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())


def _describe(exc: BaseException) -> str:
    if isinstance(exc, EndOfFile):
        return 'unexpected end of file (truncated recording?)'
    if isinstance(exc, InvalidMagic):
        return 'bad magic bytes (not an MCAP file, or truncated)'
    if isinstance(exc, struct.error):
        return f'truncated or malformed record ({exc})'
    if isinstance(exc, CRCValidationError):
        return f'chunk CRC mismatch (corrupted data): {exc}'
    if isinstance(exc, RecordLengthLimitExceeded):
        return f'record length larger than the file (corrupted data): {exc}'
    return f'{type(exc).__name__}: {exc}'


def _iter_records(path: str, expand_chunks: bool = True) -> Iterator[tuple[int, Any]]:
    """``(offset, record)`` in file order, chunks expanded (offset: of the record or its chunk) unless
    ``expand_chunks`` is False (then a chunk is one record, not decompressed).

    Raises McapReadError with the offset of the record that cannot be read.
    """
    size = os.path.getsize(path)
    with open(path, 'rb') as f:
        records = iter(StreamReader(f, emit_chunks=True, record_size_limit=max(size, 1)).records)
        offset = 0
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except Exception as exc:  # a corrupted file can fail in many ways inside the mcap reader
                raise McapReadError(path, offset, _describe(exc), size) from exc
            if isinstance(record, Chunk) and expand_chunks:
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except Exception as exc:  # zstd/lz4 errors have no common base class
                    raise McapReadError(path, offset, f'chunk cannot be decoded: {_describe(exc)}', size) from exc
                for item in inner:
                    yield offset, item
            else:
                yield offset, record
            offset = f.tell()


def iter_raw_messages(
    path: str | os.PathLike[str],
    topics: Iterable[str] | None = None,
    salvage: bool = False,
    info: ScanResult | None = None,
) -> Iterator[RawMessage]:
    """Messages in file order. On a read failure raise McapReadError, or with ``salvage`` stop there.

    ``info`` (optional) is filled as reading goes: topics, counts, times, completeness, error.
    """
    path = os.fspath(path)
    wanted = set(topics) if topics is not None else None
    info = info if info is not None else ScanResult(path, os.path.getsize(path))
    schemas: dict[int, Schema] = {}
    channels: dict[int, TopicInfo] = {}
    try:
        for offset, record in _iter_records(path):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                schema = schemas.get(record.schema_id)
                type_name = schema.name if schema else ''
                text = schema.data.decode('utf-8', 'replace') if schema else ''
                channels[record.id] = TopicInfo(record.topic, type_name, text, dict(record.metadata))
                info.topics.setdefault(record.topic, channels[record.id])
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    raise McapReadError(
                        path, offset, f'message on unknown channel id {record.channel_id}', info.size_bytes
                    )
                if wanted is not None and channel.topic not in wanted:
                    continue
                info.message_counts[channel.topic] = info.message_counts.get(channel.topic, 0) + 1
                t = record.log_time
                info.start_time_ns = t if info.start_time_ns is None else min(info.start_time_ns, t)
                info.end_time_ns = t if info.end_time_ns is None else max(info.end_time_ns, t)
                yield RawMessage(channel.topic, channel.type_name, record.log_time, record.publish_time,
                                 record.data, record.channel_id)
            elif isinstance(record, Footer):
                info.complete = True
    except McapReadError as exc:
        info.error = exc
        info.complete = False
        if not salvage:
            raise


def scan(path: str | os.PathLike[str], topics: Iterable[str] | None = None) -> ScanResult:
    """Read the whole file once (decompressing and checking every chunk); never raises McapReadError."""
    path = os.fspath(path)
    info = ScanResult(path, os.path.getsize(path))
    for _ in iter_raw_messages(path, topics, salvage=True, info=info):
        pass
    return info


def read_attachments(path: str | os.PathLike[str], salvage: bool = False) -> dict[str, bytes]:
    """``{name: data}`` of the file's attachments, in one pass over its records (chunks are skipped, not
    decompressed). A read failure raises McapReadError, or with ``salvage`` ends the pass there."""
    found: dict[str, bytes] = {}
    try:
        for _, record in _iter_records(os.fspath(path), expand_chunks=False):
            if isinstance(record, Attachment):
                found[record.name] = record.data
            elif isinstance(record, DataEnd | Footer):
                break
    except McapReadError:
        if not salvage:
            raise
    return found


def deserialize(raw: RawMessage, cls: type | None = None) -> Any:
    """The ROS message object of ``raw`` (rclpy.serialization)."""
    from rclpy.serialization import deserialize_message

    return deserialize_message(raw.data, cls or import_message_class(raw.type_name))


def read_messages(
    path: str | os.PathLike[str], topics: Iterable[str] | None = None, salvage: bool = False
) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, message)`` in file order, deserialized with the installed classes.

    Topics whose type cannot be imported are skipped (``scan(path).topics`` lists them all).
    """
    classes: dict[str, type | None] = {}
    for raw in iter_raw_messages(path, topics, salvage=salvage):
        if raw.type_name not in classes:
            try:
                classes[raw.type_name] = import_message_class(raw.type_name)
            except UnknownMessageType:
                classes[raw.type_name] = None
        cls = classes[raw.type_name]
        if cls is not None:
            yield raw.topic, raw.log_time_ns, deserialize(raw, cls)
