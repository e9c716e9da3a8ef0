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

"""Read ParaSync / rosbag2 MCAP bags, including truncated ones (recorder killed: no summary, no footer). ROS-free.

A bag is given as its rosbag2 folder or its .mcap file (:func:`parasync_core.bagpaths.storage`). Topics are named
as in :mod:`parasync_core.topics` whatever namespace the cabinet ran in (a bag of a cabinet under /cab1 records
/cab1/joint_states: it is ``joint_states`` here, :func:`parasync_core.topics.table_name`; ``BagInfo.recorded``
holds the names as recorded); a topic of no cabinet keeps its recorded name.

Complete files are read the ordinary way; a file without a valid footer is scanned record by record and read
up to the last complete chunk (CRC-checked), and reported as ``truncated``. Messages come in file order, which
is the order the recorder received them.
"""
from __future__ import annotations

import io
import mmap
import struct
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Iterable, Iterator, NamedTuple

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from parasync_core import bagpaths, wire
from parasync_core.topics import JOINT_STATES, table_name

MAGIC = b'\x89MCAP0\r\n'
#: The rosbag2 record's ``custom_data`` key of the wall time of sim time 0 (as :mod:`.bag_writer` writes it).
TIME_ORIGIN_KEY = 'sim_time_origin_ns'


class BagError(Exception):
    """The file is missing, empty or not an MCAP bag (the message names the path)."""


class BagTruncatedWarning(UserWarning):
    """A bag was read up to its last complete chunk because it has no footer (the writer was killed)."""


class BagMessage(NamedTuple):
    topic: str
    msgtype: str
    log_time_ns: int
    data: Any  #: the decoded message, or the CDR bytes with ``decode=False``


@dataclass
class BagInfo:
    """What is in a bag: per-topic counts and types, log-time range, metadata records, truncation."""

    path: str
    counts: dict[str, int]
    types: dict[str, str]
    start_ns: int | None
    end_ns: int | None
    truncated: bool
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    chunk_count: int = 0
    profile: str = ''
    library: str = ''
    reason: str = ''  #: why the file counts as truncated ('' if it is complete)
    recorded: dict[str, str] = field(default_factory=dict)  #: topic → its name in the bag

    @property
    def namespace(self) -> str:
        """The namespace the recorded cabinet ran in ('' for none): what precedes its /joint_states."""
        name = self.recorded.get(JOINT_STATES, '')
        return name.removesuffix('/' + JOINT_STATES)

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    @property
    def rosbag2(self) -> dict[str, Any] | None:
        """The parsed ``serialized_metadata`` YAML of the ``rosbag2`` record, if present."""
        text = self.metadata.get('rosbag2', {}).get('serialized_metadata')
        return yaml.safe_load(text) if text else None

    @property
    def time_origin_ns(self) -> int | None:
        """Wall time of sim time 0 [ns since the epoch]: log time − sim stamp (None without a rosbag2 record,
        e.g. a truncated bag)."""
        value = ((self.rosbag2 or {}).get('custom_data') or {}).get(TIME_ORIGIN_KEY)
        return None if value is None else int(value)


class _Strict:
    """A binary file whose read(n) returns exactly n bytes or raises EndOfFile (mcap's stream reader
    would otherwise parse a short read at the cut as if it were a whole record)."""

    def __init__(self, f: IO[bytes]):
        self._f = f

    def read(self, n: int = -1) -> bytes:
        data = self._f.read(n)
        if n is not None and n >= 0 and len(data) != n:
            raise EndOfFile()
        return data


def _open(path: str | Path) -> IO[bytes]:
    path = Path(path)
    try:
        f = open(path, 'rb')
    except OSError as exc:
        raise BagError(f'{path}: cannot open bag: {exc}') from exc
    head = f.read(len(MAGIC))
    if not head:
        f.close()
        raise BagError(f'{path}: empty file, not an MCAP bag')
    if not MAGIC.startswith(head) or (len(head) == len(MAGIC) and head != MAGIC):
        f.close()
        raise BagError(f'{path}: not an MCAP file (starts with {head!r})')
    f.seek(0)
    return f


class _Scan:
    """Sequential pass over all records; collects schemas, channels, metadata and truncation."""

    def __init__(self, path: str | Path):
        self.path = bagpaths.storage(path)
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: dict[str, dict[str, str]] = {}
        self.header: Header | None = None
        self.chunk_count = 0
        self.truncated = False
        self.reason = ''

    def _stop(self, reason: str) -> None:
        self.truncated = True
        self.reason = reason

    def messages(self) -> Iterator[Message]:
        f = _open(self.path)
        try:
            if len(f.read(len(MAGIC))) < len(MAGIC):
                self._stop('file ends inside the magic')
                return
            f.seek(0)
            records = StreamReader(_Strict(f), emit_chunks=True, validate_crcs=True).records
            footer = False
            while True:
                try:
                    rec = next(records)
                except StopIteration:
                    break
                except (EndOfFile, McapError, ValueError, EOFError, MemoryError) as exc:
                    self._stop(f'file ends or is damaged after {self.chunk_count} complete chunks '
                               f'({type(exc).__name__}: {exc})')
                    return
                except Exception as exc:  # noqa: BLE001 - struct.error, zstd/lz4 errors on a cut chunk
                    self._stop(f'unreadable record after {self.chunk_count} chunks ({type(exc).__name__}: {exc})')
                    return
                if isinstance(rec, Chunk):
                    try:
                        inner = breakup_chunk(rec, validate_crc=True)
                    except Exception as exc:  # noqa: BLE001 - a chunk damaged in place
                        self._stop(f'chunk {self.chunk_count} unreadable ({type(exc).__name__}: {exc})')
                        return
                    self.chunk_count += 1
                    for r in inner:
                        if isinstance(r, Message):
                            yield r
                        else:
                            self._note(r)
                elif isinstance(rec, Message):
                    yield rec
                elif isinstance(rec, Footer):
                    footer = True
                    if not rec.summary_start:     # no summary: sealed after a failed write (bag_writer.SEAL)
                        self._stop(f'cut after {self.chunk_count} complete chunks by a failed write (sealed)')
                else:
                    self._note(rec)
            if not footer:
                self._stop('no footer')
        finally:
            f.close()

    def _note(self, rec: Any) -> None:
        if isinstance(rec, Schema):
            self.schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            self.channels[rec.id] = rec
        elif isinstance(rec, Metadata):
            self.metadata[rec.name] = dict(rec.metadata)
        elif isinstance(rec, Header):
            self.header = rec


def _summary_info(path: Path) -> BagInfo | None:
    """BagInfo from the summary section of a complete file, or None if it has none / is cut."""
    try:
        with open(path, 'rb') as f:
            reader = SeekingReader(f, validate_crcs=True)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                return None
            header = reader.get_header()
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    except Exception:  # noqa: BLE001 - any failure means: scan the file instead
        return None
    stats = summary.statistics
    counts, types, recorded = _topics(summary.channels, summary.schemas, stats.channel_message_counts)
    has = stats.message_count > 0
    return BagInfo(str(path), counts, types, stats.message_start_time if has else None,
                   stats.message_end_time if has else None, False, metadata, stats.chunk_count,
                   header.profile, header.library, recorded=recorded)


def topic_of(channel: str) -> str:
    """A recorded channel's topic: its table name (in any namespace), else the channel's own name."""
    return table_name(channel) or channel


def _topics(channels: dict, schemas: dict, channel_counts: dict) -> tuple[dict, dict, dict]:
    """Messages, type and recorded name per topic (:func:`topic_of`) of a bag's channels."""
    counts: dict[str, int] = {}
    types: dict[str, str] = {}
    recorded: dict[str, str] = {}
    for cid, ch in channels.items():
        topic = topic_of(ch.topic)
        counts[topic] = counts.get(topic, 0) + channel_counts.get(cid, 0)
        schema = schemas.get(ch.schema_id)
        types[topic] = schema.name if schema else ''
        recorded[topic] = ch.topic
    return counts, types, recorded


def inspect(path: str | Path) -> BagInfo:
    """Counts, types, log-time range, metadata and the truncated flag of a bag. Never fails on a cut
    file; raises :class:`BagError` for a missing, empty or non-MCAP file."""
    path = bagpaths.storage(path)
    _open(path).close()
    info = _summary_info(path)
    if info is not None:
        return info
    scan = _Scan(path)
    counts: dict[int, int] = {}
    start = end = None
    for m in scan.messages():
        counts[m.channel_id] = counts.get(m.channel_id, 0) + 1
        start = m.log_time if start is None or m.log_time < start else start
        end = m.log_time if end is None or m.log_time > end else end
    topic_counts, types, recorded = _topics(scan.channels, scan.schemas, counts)
    header = scan.header
    return BagInfo(str(path), topic_counts, types, start, end, scan.truncated, scan.metadata,
                   scan.chunk_count, header.profile if header else '', header.library if header else '',
                   scan.reason, recorded)


def read_messages(path: str | Path, topics: Iterable[str] | None = None, decode: bool = True,
                  strict: bool = False) -> Iterator[BagMessage]:
    """Yield :class:`BagMessage` (topic, msgtype, log_time_ns, message or bytes) in file order.

    ``topics`` restricts to those topics (table names match a cabinet's in any namespace,
    :func:`parasync_core.topics.recorded_as`); ``decode`` decodes with :func:`parasync_core.wire.decode` (the types of
    ``parasync_core.topics``: a String is its text, a Clock its stamp [ns], the others the wire's named tuples;
    :class:`BagError` for another type), else the data are the CDR bytes.
    A truncated file yields everything up to its last complete chunk, then warns
    (:class:`BagTruncatedWarning`), or raises :class:`BagError` with ``strict``.
    """
    wanted = list(topics) if topics is not None else None
    scan = _Scan(path)
    for m in scan.messages():
        ch = scan.channels.get(m.channel_id)
        if ch is None:
            raise BagError(f'{path}: message on unknown channel {m.channel_id}')
        if wanted is not None and table_name(ch.topic, wanted) is None:
            continue
        schema = scan.schemas.get(ch.schema_id)
        msgtype = schema.name if schema else ''
        data: Any = m.data
        if decode:
            if ch.message_encoding != 'cdr' or msgtype not in wire.DECODERS:
                raise BagError(f'{path}: no decoder for {ch.topic} ({ch.message_encoding}, {msgtype})')
            data = wire.decode(msgtype, m.data)
        yield BagMessage(topic_of(ch.topic), msgtype, m.log_time, data)
    if scan.truncated:
        text = f'{path}: truncated bag read up to its last complete chunk: {scan.reason}'
        if strict:
            raise BagError(text)
        warnings.warn(text, BagTruncatedWarning, stacklevel=2)


def topic_counts(path: str | Path) -> dict[str, int]:
    """Messages per topic (from the summary, or counted in a truncated file)."""
    return inspect(path).counts


def read_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    """The bag's metadata records by name (e.g. ``rosbag2``, ``parasync``); {} for a truncated bag."""
    return inspect(path).metadata


# --- raw bytes per topic, fast -------------------------------------------------------------------------------

def _raw_fast(path: Path, topics: Iterable[str]) -> dict[str, list]:
    """Raw message bytes per analysed topic (table names, in any namespace) of a complete bag, chunk by chunk.

    :func:`read_messages` parses every record into an object (≈ 8 µs per message); for the 10⁶-message bags of
    long runs this loop only slices the decompressed chunks (≈ 1 µs per record). Used only for complete files:
    truncated ones, and anything unexpected here, go through :func:`read_messages`.
    """
    raw: dict[str, list] = {t: [] for t in topics}
    wanted: dict[int, list] = {}
    unpack_q = struct.Struct('<Q').unpack_from
    unpack_h = struct.Struct('<H').unpack_from

    def channel(ch: Channel) -> None:
        name = table_name(ch.topic, raw)
        if name is not None:
            wanted[ch.id] = raw[name]

    def records(data: bytes) -> None:
        """Message and Channel records of a chunk's (decompressed) record bytes."""
        pos, end = 0, len(data)
        while pos < end:
            op = data[pos]
            ln = unpack_q(data, pos + 1)[0]
            body = pos + 9
            if op == Opcode.MESSAGE:
                out = wanted.get(unpack_h(data, body)[0])
                if out is not None:
                    out.append(data[body + 22:body + ln])
            elif op == Opcode.CHANNEL:
                channel(Channel.read(ReadDataStream(io.BytesIO(data[body:body + ln]))))
            pos = body + ln
        if pos != end:
            raise ValueError('chunk records overrun the chunk')

    with open(path, 'rb') as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
        if buf[:len(MAGIC)] != MAGIC:
            raise ValueError('not an MCAP file')
        _walk(buf, records, channel, unpack_q)
    return raw


def _walk(buf, records, channel, unpack_q) -> None:
    """The top-level records of an MCAP file up to its footer: chunks decompressed and handed to ``records``."""
    pos, end = 8, len(buf)
    while pos < end:
        op = buf[pos]
        ln = unpack_q(buf, pos + 1)[0]
        body = pos + 9
        if body + ln > end:
            raise ValueError('record runs past the end of the file')
        if op == Opcode.CHUNK:
            usize, crc, clen = struct.unpack_from('<QII', buf, body + 16)
            compression = buf[body + 32:body + 32 + clen].decode()
            rlen = unpack_q(buf, body + 32 + clen)[0]
            rstart = body + 40 + clen
            data = buf[rstart:rstart + rlen]
            if compression == 'zstd':
                import zstandard
                data = zstandard.decompress(data, usize)
            elif compression == 'lz4':
                import lz4.frame
                data = lz4.frame.decompress(data)
            elif compression != '':
                raise ValueError(f'unsupported chunk compression {compression!r}')
            if crc and zlib.crc32(data) != crc:
                raise ValueError('chunk CRC mismatch')
            records(data)
        elif op == Opcode.MESSAGE:
            records(buf[pos:body + ln])
        elif op == Opcode.CHANNEL:
            channel(Channel.read(ReadDataStream(io.BytesIO(buf[body:body + ln]))))
        elif op == Opcode.FOOTER:
            break
        pos = body + ln
    else:
        raise ValueError('no footer')


def raw_by_topic(path: str | Path, topics: Iterable[str], truncated: bool) -> dict[str, list]:
    """The raw (CDR) message bytes of each of ``topics``, in log order, in one pass over the bag: the fast chunk
    walk for a complete file, :func:`read_messages` (up to the last complete chunk, without a warning: the
    caller knows ``truncated`` from :func:`inspect`) for a truncated one or anything the walk does not expect."""
    topics = list(topics)
    if not truncated:
        try:
            return _raw_fast(bagpaths.storage(path), topics)
        except Exception:  # noqa: BLE001 - let read_messages diagnose it
            pass
    raw: dict[str, list] = {t: [] for t in topics}
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', BagTruncatedWarning)
        for topic, _msgtype, _log_ns, data in read_messages(path, topics=topics, decode=False):
            raw[table_name(topic, topics)].append(data if isinstance(data, bytes) else bytes(data))
    return raw
