# Copyright 2026 ParaSync developers
# SPDX-License-Identifier: Apache-2.0
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Write rosbag2 bags: a folder with the MCAP file (profile ``ros2``, ``ros2msg`` schemas, CDR messages) and
``metadata.yaml`` (:mod:`parasync_core.bagpaths`). ROS-free.

Messages are serialized CDR bytes: what the recorder takes off DDS, what the in-process export encodes with
:mod:`parasync_core.wire`, so the graph's recorder and the export write the same bags.

Times: a message's log and publish time are ``time_origin_ns`` (the wall time of sim time 0: when the recording
or export started, ns since the Unix epoch) + its sim stamp (:meth:`BagWriter.write`), so a bag sits on a real
timeline; the sim stamp stays in the message's header, and the origin is in the rosbag2 record's
``custom_data`` (``sim_time_origin_ns``).

Offered QoS: a topic's ``offered_qos_profiles`` (channel metadata and rosbag2 record) are what its writer is told
(:meth:`BagWriter.offer`); a channel is registered at its first message (or at close), with the profiles
known by then, and the rosbag2 record at close lists every profile offered over the run.

Durability: the file is written unbuffered, so every finished chunk is in the kernel when the next message
arrives; a SIGKILL loses at most the chunk that was still open (and the summary / footer / metadata, which
:mod:`parasync_record.bag_reader` detects and reports as ``truncated``). A write that fails (a full disk:
``ENOSPC``) is cut back to the end of the last whole record and the writer stops (:attr:`BagWriter.failed`): the
bag stays readable up to its last complete chunk, as after a SIGKILL. At close such a file is sealed with a data
end and a footer without a summary (:data:`SEAL`, 50 bytes, where the cut freed room): a valid MCAP that readers
which need a footer (rosbags) scan, and that :mod:`.bag_reader` still reports as truncated (no summary).

``metadata.yaml`` (rosbag2's ``rosbag2_bagfile_information``, what ``ros2 bag info`` and the ``rosbags`` library
read) is written when the bag is closed: for a complete bag from the writer's counts, for one cut short by a failed
write from the file read back up to its last complete chunk (what it holds), ``custom_data.truncated`` saying why.
A SIGKILLed writer leaves none (``ros2 bag reindex`` makes one; ParaSync's own reader needs none).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import CompressionType, Writer

from parasync_core import bagpaths
from parasync_core.topics import resolve

from .bag_reader import TIME_ORIGIN_KEY, BagInfo, inspect
from .msgdefs import full_definition, type_hash

try:
    from importlib.metadata import version as _version
    _MCAP_VERSION = _version('mcap')
except Exception:  # noqa: BLE001 - only used in the library string
    _MCAP_VERSION = '?'

#: DataEnd (crc 0: not computed), Footer (no summary section: summary_start 0), the closing magic (MCAP spec)
SEAL = (bytes([0x0F]) + (4).to_bytes(8, 'little') + bytes(4)
        + bytes([0x02]) + (20).to_bytes(8, 'little') + bytes(20) + b'\x89MCAP0\r\n')
LIBRARY = f'parasync_record/0.1.0 (mcap-python/{_MCAP_VERSION})'
DEFAULT_CHUNK_SIZE = 1024 * 1024
#: rosbag2 metadata version written in the ``rosbag2`` record (Jazzy).
ROSBAG2_METADATA_VERSION = 9


def default_compression() -> CompressionType:
    """zstd if the ``zstandard`` module is importable (mcap needs it), else none."""
    try:
        import zstandard  # noqa: F401
    except ImportError:
        return CompressionType.NONE
    return CompressionType.ZSTD


def _compression(value: CompressionType | str | None) -> CompressionType:
    if value is None or value == 'auto':
        return default_compression()
    if isinstance(value, CompressionType):
        return value
    names = {'none': CompressionType.NONE, '': CompressionType.NONE, 'lz4': CompressionType.LZ4,
             'zstd': CompressionType.ZSTD}
    if value.lower() not in names:
        raise ValueError(f'compression must be one of auto, none, lz4, zstd; got {value!r}')
    return names[value.lower()]


class _Unbuffered:
    """A write-only file that hands every write to the OS at once (deliberately not an io.RawIOBase,
    which mcap's Writer would wrap in a BufferedWriter)."""

    def __init__(self, path: Path):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)   # never over an existing file
        self._pos = 0

    def write(self, data) -> int:
        """All of ``data`` (one or more whole MCAP records), or nothing: on an error the file is truncated back to
        where this write began, so it ends after a whole record, and the error is raised."""
        view, start = memoryview(data).cast('B'), self._pos
        try:
            while view:
                n = os.write(self._fd, view)
                view = view[n:]
                self._pos += n
        except OSError:
            os.ftruncate(self._fd, start)     # frees what the partial record took; allowed on a full disk
            self._pos = start
            raise
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def fsync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


@dataclass
class _Topic:
    name: str   #: the recorded (fully qualified) name
    msgtype: str
    schema_id: int
    type_hash: str
    offered: list[dict[str, Any]] = field(default_factory=list)
    channel_id: int | None = None
    count: int = 0


class BagWriter:
    """A rosbag2-style MCAP writer: one channel per topic, schemas shared per type.

    ``output`` is a bag folder (or its .mcap name, :func:`parasync_core.bagpaths.folder`; parent directories are
    created; the MCAP written unbuffered; an existing folder is never written into: :class:`FileExistsError`) or a
    binary stream (no ``metadata.yaml`` then) (e.g. ``io.BytesIO``; not closed). ``compression``:
    'auto' (zstd if available else none), 'none', 'lz4', 'zstd' or a :class:`mcap.writer.CompressionType`.
    ``time_origin_ns``: wall time of sim time 0 [ns since the epoch] (default: now).
    """

    def __init__(self, output: str | os.PathLike | IO[bytes], chunk_size: int = DEFAULT_CHUNK_SIZE,
                 compression: CompressionType | str | None = 'auto', library: str = LIBRARY,
                 time_origin_ns: int | None = None):
        if chunk_size < 1:
            raise ValueError(f'chunk_size must be ≥ 1, got {chunk_size}')
        self.time_origin_ns = time.time_ns() if time_origin_ns is None else int(time_origin_ns)
        self._file: _Unbuffered | None = None
        self.folder: Path | None = None
        if isinstance(output, (str, os.PathLike)):
            self.folder = bagpaths.folder(output)
            self.folder.parent.mkdir(parents=True, exist_ok=True)
            self.folder.mkdir()                  # FileExistsError: never into a folder this writer did not make
            self.path: Path | None = self.folder / bagpaths.storage_name(self.folder.name)
            self._file = _Unbuffered(self.path)
            stream: Any = self._file
        else:
            self.path = None
            stream = output
        self.compression = _compression(compression)
        self._writer = Writer(stream, chunk_size=int(chunk_size), compression=self.compression)
        self._writer.start(profile=Profile.ROS2, library=library)
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self.closed = False
        #: the write error that stopped this writer (the file then ends after its last whole record), else None
        self.failed: OSError | None = None

    # -- topics -------------------------------------------------------------------------------------------
    def add_topic(self, topic: str, msgtype: str, offered: list[dict[str, Any]] = (),
                  definition: str | None = None, name: str | None = None) -> None:
        """Declare ``topic`` of ``msgtype`` (``pkg/msg/Type``) with the QoS profiles ``offered`` so far (rosbag2
        form, :func:`parasync_record.qos.offered_profile`), recorded as ``name`` (default: the topic resolved
        without a namespace, :func:`parasync_core.topics.resolve`). Idempotent for the same type; ``definition``
        overrides :func:`~parasync_record.msgdefs.full_definition`."""
        if topic in self._topics:
            if self._topics[topic].msgtype != msgtype:
                raise ValueError(f'{topic} already added with type {self._topics[topic].msgtype}')
            self.offer(topic, offered)
            return
        schema_id = self._schemas.get(msgtype)
        if schema_id is None:
            text = definition if definition is not None else full_definition(msgtype)
            schema_id = self._writer.register_schema(msgtype, SchemaEncoding.ROS2, text.encode())
            self._schemas[msgtype] = schema_id
        self._topics[topic] = _Topic(name or resolve(topic), msgtype, schema_id, type_hash(msgtype))
        self.offer(topic, offered)

    def offer(self, topic: str, profiles: list[dict[str, Any]]) -> None:
        """Add the QoS ``profiles`` the publishers of ``topic`` offer, each distinct profile once: in the channel's
        metadata if it has no message yet, in the rosbag2 record at close in any case."""
        offered = self._topics[topic].offered
        for p in profiles:
            if p not in offered:
                offered.append(p)

    def _channel(self, t: _Topic) -> int:
        if t.channel_id is None:
            t.channel_id = self._writer.register_channel(
                topic=t.name, message_encoding=MessageEncoding.CDR, schema_id=t.schema_id,
                metadata={'offered_qos_profiles': _yaml(t.offered), 'topic_type_hash': t.type_hash})
        return t.channel_id

    # -- messages -----------------------------------------------------------------------------------------
    def write(self, topic: str, data: bytes, stamp_ns: int) -> None:
        """Append serialized CDR ``data`` whose sim time is ``stamp_ns``: log and publish time are the origin +
        ``stamp_ns``."""
        t = self.time_origin_ns + stamp_ns
        self.write_raw(topic, data, t, t)

    def write_raw(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append serialized CDR ``data`` on ``topic`` at MCAP log time ``log_time_ns`` (publish time: the same
        unless given; sequence numbers count per channel from 0)."""
        if self.failed is not None:
            raise self.failed
        t = self._topics[topic]
        try:
            self._writer.add_message(channel_id=self._channel(t), log_time=log_time_ns, data=data,
                                     publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
                                     sequence=t.count)
        except OSError as exc:
            self.failed = exc
            raise
        t.count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if self._end_ns is None or log_time_ns > self._end_ns:
            self._end_ns = log_time_ns

    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic (every added topic, zeros included)."""
        return {topic: t.count for topic, t in self._topics.items()}

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self._topics.values())

    # -- closing ------------------------------------------------------------------------------------------
    def rosbag2_metadata(self, written: BagInfo | None = None) -> dict[str, Any]:
        """The BagMetadata rosbag2 (Jazzy, version 9) would serialize for this bag so far, or for what the file
        ``written`` holds (:func:`~.bag_reader.inspect` of a file cut short)."""
        counts = {t.name: t.count for t in self._topics.values()} if written is None else \
            {t.name: written.counts.get(t.name, 0) for t in self._topics.values()}
        first, last = (self._start_ns, self._end_ns) if written is None else (written.start_ns, written.end_ns)
        start = self.time_origin_ns if first is None else first
        duration = (last - start) if last is not None else 0
        name = self.path.name if self.path is not None else ''
        total = sum(counts.values())
        topics = [{
            'topic_metadata': {
                'name': t.name, 'type': t.msgtype, 'serialization_format': 'cdr',
                'offered_qos_profiles': t.offered,
                'type_description_hash': t.type_hash},
            'message_count': counts[t.name]} for t in self._topics.values()]
        custom = {TIME_ORIGIN_KEY: str(self.time_origin_ns)}
        if written is not None:
            custom['truncated'] = written.reason or 'the writer stopped'
        return {
            'version': ROSBAG2_METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': total,
            'topics_with_message_count': topics,
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [name],
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': total}],
            'custom_data': custom,
            'ros_distro': os.environ.get('ROS_DISTRO', 'jazzy'),
        }

    def write_metadata_yaml(self) -> None:
        """``<folder>/metadata.yaml`` as rosbag2 writes it, for what the file holds (see the module docstring)."""
        if self.folder is None:
            return
        written = None if self.failed is None else inspect(self.path)
        text = yaml.safe_dump({'rosbag2_bagfile_information': self.rosbag2_metadata(written)}, sort_keys=False,
                              default_flow_style=False)
        (self.folder / bagpaths.METADATA).write_text(text, encoding='utf-8')

    def flush(self) -> None:
        """Close the open chunk and write it out now (crash safety: a SIGKILL loses only what came after)."""
        if not self.closed and self.failed is None:
            try:
                self._writer.flush()
            except OSError as exc:
                self.failed = exc
                raise

    def close(self, extra_metadata: dict[str, str] | None = None) -> None:
        """Finish the file: the ``rosbag2`` metadata record (``serialized_metadata`` YAML), the ``parasync``
        record with ``extra_metadata`` if given (values made str), summary, footer. Idempotent. A writer that
        :attr:`failed` only closes its file (which ends after its last whole record); a write error while closing
        makes it :attr:`failed` and is raised."""
        if self.closed:
            return
        self.closed = True
        try:
            if self.failed is None:
                self._finish(extra_metadata)
        except OSError as exc:
            self.failed = exc
            raise
        finally:
            if self._file is not None:
                self._seal()
                self._file.close()
            self._metadata_file()

    def _seal(self) -> None:
        """End a file cut short by a failed write with :data:`SEAL` (left cut if even that cannot be written)."""
        if self.failed is None:
            return
        try:
            self._file.write(SEAL)
        except OSError:
            pass      # the file is cut back to its last whole record again: readable by bag_reader as before

    def _metadata_file(self) -> None:
        """metadata.yaml at close; a write error (the disk still full) leaves the bag without one, not unclosed."""
        try:
            self.write_metadata_yaml()
        except OSError as exc:
            self.failed = self.failed or exc

    def _finish(self, extra_metadata: dict[str, str] | None) -> None:
        for t in self._topics.values():   # topics without a message are in the summary too
            self._channel(t)
        self._writer.flush()  # the open chunk first, so data precede the metadata records
        meta = yaml.safe_dump(self.rosbag2_metadata(), sort_keys=False, default_flow_style=False)
        self._writer.add_metadata('rosbag2', {'serialized_metadata': meta})
        if extra_metadata:
            self._writer.add_metadata('parasync', {str(k): str(v) for k, v in extra_metadata.items()})
        self._writer.finish()

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _yaml(profiles: list[dict[str, Any]]) -> str:
    """The channel metadata value ``offered_qos_profiles``: the profiles as a YAML list (rosbag2's form)."""
    return yaml.safe_dump(list(profiles), sort_keys=False, default_flow_style=False)
