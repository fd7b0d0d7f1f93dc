"""MCAP recording as rosbag2 (Jazzy) bag directories, and a reader that also reads unfinished files.

A bag is a directory ``<name>/`` holding ``<name>_0.mcap`` and ``metadata.yaml`` as rosbag2 Jazzy
writes them (metadata version 9, storage ``mcap``), so ``ros2 bag info`` / ``ros2 bag play`` and
Foxglove open it.  The MCAP file uses profile ``ros2``, message encoding ``cdr``, schema encoding
``ros2msg`` with the full dependency text, type names ``pkg/msg/Type`` and, on every channel, the
metadata ``offered_qos_profiles`` (YAML, as rosbag2 writes it) and ``topic_type_hash``.

Messages go through the plain ``mcap`` Writer (mcap-ros2-support cannot set channel metadata) with
the bytes a subscriber receives (:func:`cdr.wire_bytes`: ``serialize_message`` cut to the true CDR
length); chunks are zstd-compressed.  A background
thread closes the open chunk and rewrites ``metadata.yaml`` every ``flush_period`` seconds, so a
process killed with SIGKILL loses at most that much; :func:`read_bag` reads such a file linearly up
to its last complete chunk.
"""
from __future__ import annotations

import importlib
import json
import os
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Optional

import yaml
from mcap.records import Channel, DataEnd, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from rclpy.serialization import deserialize_message

from .cdr import wire_bytes

METADATA_FILE = "metadata.yaml"
ROSBAG2_METADATA_VERSION = 9  # rosbag2 Jazzy
SEPARATOR = "=" * 80
# rosbag2 writes "infinite" durations as the largest rmw time it can represent
_INFINITE = {"sec": 9223372036, "nsec": 854775807}
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string", "wstring"}


# ---------------------------------------------------------------- types, schemas, QoS

def type_name(msg_type) -> str:
    """'pkg/msg/Type' of a generated message class."""
    module = msg_type.__module__.split(".")
    return f"{module[0]}/{module[1]}/{msg_type.__name__}"


def message_class(name: str):
    """The generated class for 'pkg/msg/Type' (or 'pkg/Type')."""
    parts = name.split("/")
    pkg, kind, cls = (parts[0], "msg", parts[1]) if len(parts) == 2 else parts
    return getattr(importlib.import_module(f"{pkg}.{kind}"), cls)


def _share_dir(package: str) -> Path:
    """share/<package> from the ament index, else beside the package's Python module or in the
    interpreter's prefix (ROS wheels in a venv install interfaces to <venv>/share)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package))
    except (ImportError, LookupError):
        pass
    module = importlib.import_module(package)
    candidates = [Path(p).parent for p in getattr(module, "__path__", [])]
    candidates = [parent for c in candidates for parent in [c, *c.parents]] + [Path(sys.prefix)]
    for prefix in candidates:
        if (prefix / "share" / package).is_dir():
            return prefix / "share" / package
    raise LookupError(f"share directory of {package} not found (is AMENT_PREFIX_PATH set?)")


def _msg_file(name: str, suffix: str) -> Path:
    pkg, kind, cls = name.split("/")
    return _share_dir(pkg) / kind / f"{cls}.{suffix}"


def _dependencies(text: str, package: str) -> list:
    """Message types used by the fields of a .msg text, as 'pkg/msg/Type'."""
    deps = []
    for line in text.splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) < 2:
            continue
        base = words[0].split("[", 1)[0].split("<=", 1)[0]
        if base in _PRIMITIVES:  # constants are always primitive, so this skips them too
            continue
        parts = base.split("/")
        dep = f"{parts[0]}/msg/{parts[-1]}" if len(parts) > 1 else f"{package}/msg/{base}"
        if dep == f"{package}/msg/Header" and package != "std_msgs":
            dep = "std_msgs/msg/Header"
        deps.append(dep)
    return deps


def message_definition(name: str) -> str:
    """The ros2msg schema text: the type's .msg followed by every dependency, as rosbag2 does."""
    text = _msg_file(name, "msg").read_text()
    parts, seen, todo = [text.rstrip("\n")], {name}, _dependencies(text, name.split("/")[0])
    while todo:
        dep = todo.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        dep_text = _msg_file(dep, "msg").read_text()
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{dep_text.rstrip(chr(10))}")
        todo.extend(_dependencies(dep_text, dep.split("/")[0]))
    return "\n".join(parts) + "\n"


def type_hash(name: str) -> str:
    """The RIHS01 type description hash rosidl generated for the type ('' if unknown)."""
    try:
        data = json.loads(_msg_file(name, "json").read_text())
    except (OSError, ValueError, LookupError):
        return ""
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == name:
            return entry.get("hash_string", "")
    return ""


@dataclass(frozen=True)
class Qos:
    """The offered QoS of a recorded topic (what a player should offer again)."""

    depth: int = 10
    transient_local: bool = False
    reliable: bool = True

    def profile(self) -> dict:
        """One entry of rosbag2 Jazzy's ``offered_qos_profiles``."""
        return {
            "history": "keep_last",
            "depth": self.depth,
            "reliability": "reliable" if self.reliable else "best_effort",
            "durability": "transient_local" if self.transient_local else "volatile",
            "deadline": dict(_INFINITE),
            "lifespan": dict(_INFINITE),
            "liveliness": "automatic",
            "liveliness_lease_duration": dict(_INFINITE),
            "avoid_ros_namespace_conventions": False,
        }

    @classmethod
    def from_profiles(cls, profiles) -> "Qos":
        """Inverse of :meth:`profile` for a list parsed from metadata (either spelling)."""
        if isinstance(profiles, str):
            profiles = yaml.safe_load(profiles) or []
        if not profiles:
            return cls()
        p = profiles[0]
        durability = str(p.get("durability", "volatile"))
        reliability = str(p.get("reliability", "reliable"))
        return cls(depth=int(p.get("depth", 10) or 10),
                   transient_local=durability in ("transient_local", "1"),
                   reliable=reliability not in ("best_effort", "2"))

    def rclpy(self):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=self.depth,
            reliability=ReliabilityPolicy.RELIABLE if self.reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=(DurabilityPolicy.TRANSIENT_LOCAL if self.transient_local
                        else DurabilityPolicy.VOLATILE))


# ---------------------------------------------------------------- writer

@dataclass
class _Topic:
    name: str
    type: str
    qos: Qos
    channel_id: int
    count: int = 0
    flushed_count: int = 0


class BagWriter:
    """Writes one rosbag2 bag directory.  Thread-safe; use as a context manager or call close().

    ``path`` is the bag directory; it must not exist yet.  ``flush_period`` [s] bounds what a
    SIGKILL can lose (0 disables the background flusher).
    """

    def __init__(self, path, flush_period: float = 0.5, chunk_size: int = 1 << 20):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=False)
        self.file_name = f"{self.path.name}_0.mcap"
        self._file = open(self.path / self.file_name, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="hand_grip_node recorder (mcap python)")
        self._lock = threading.RLock()
        self._schemas: dict = {}
        self._topics: dict = {}
        self._start_ns: Optional[int] = None
        self._end_ns: Optional[int] = None
        self._flushed_span = (None, None)
        self._dirty = False
        self._closed = False
        self._stop = threading.Event()
        self._write_metadata(self._info(final=False))
        self._flusher = None
        if flush_period > 0:
            self._flusher = threading.Thread(target=self._flush_loop, args=(flush_period,),
                                             name=f"bag-flush-{self.path.name}", daemon=True)
            self._flusher.start()

    # -- registration and writing
    def add_topic(self, topic: str, msg_type, qos: Qos = Qos()) -> None:
        """Register a topic (idempotent).  ``msg_type``: a message class or 'pkg/msg/Type'."""
        name = msg_type if isinstance(msg_type, str) else type_name(msg_type)
        with self._lock:
            if topic in self._topics:
                return
            if name not in self._schemas:
                self._schemas[name] = self._writer.register_schema(
                    name=name, encoding="ros2msg", data=message_definition(name).encode())
            metadata = {"offered_qos_profiles": _yaml([qos.profile()]),
                        "topic_type_hash": type_hash(name)}
            channel_id = self._writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=self._schemas[name], metadata=metadata)
            self._topics[topic] = _Topic(topic, name, qos, channel_id)

    def write(self, topic: str, msg, log_time_ns: Optional[int] = None) -> None:
        """Record one message (a message object, or CDR bytes) on a registered topic."""
        data = msg if isinstance(msg, (bytes, bytearray)) else wire_bytes(msg)
        t = time.time_ns() if log_time_ns is None else int(log_time_ns)
        with self._lock:
            if self._closed:
                return
            entry = self._topics[topic]
            self._writer.add_message(channel_id=entry.channel_id, log_time=t, publish_time=t,
                                     data=bytes(data), sequence=entry.count)
            entry.count += 1
            self._start_ns = t if self._start_ns is None else min(self._start_ns, t)
            self._end_ns = t if self._end_ns is None else max(self._end_ns, t)
            self._dirty = True

    def flush(self) -> None:
        """Close the open chunk, push it to the OS and rewrite metadata.yaml to match."""
        with self._lock:
            if self._closed or not self._dirty:
                return
            self._writer.flush()
            for entry in self._topics.values():
                entry.flushed_count = entry.count
            self._flushed_span = (self._start_ns, self._end_ns)
            self._dirty = False
            self._write_metadata(self._info(final=False))

    def close(self) -> None:
        self._stop.set()
        if self._flusher is not None and self._flusher is not threading.current_thread():
            self._flusher.join(timeout=5)
        with self._lock:
            if self._closed:
                return
            for entry in self._topics.values():
                entry.flushed_count = entry.count
            self._flushed_span = (self._start_ns, self._end_ns)
            info = self._info(final=True)
            self._writer.add_metadata("rosbag2", rosbag2_record(info))
            self._writer.finish()
            self._file.close()
            self._closed = True
            self._write_metadata(info)

    @property
    def closed(self) -> bool:
        return self._closed

    def counts(self) -> dict:
        with self._lock:
            return {t.name: t.count for t in self._topics.values()}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _flush_loop(self, period: float) -> None:
        while not self._stop.wait(period):
            try:
                self.flush()
            except Exception:  # a full disk must not kill the node; close() reports it
                pass

    def _info(self, final: bool) -> dict:
        """rosbag2_bagfile_information of what has reached the file so far."""
        start, end = self._flushed_span
        return bagfile_information(self.file_name, [(t.name, t.type, t.qos, t.flushed_count)
                                                    for t in self._topics.values()],
                                   start, end, final)

    def _write_metadata(self, info: dict) -> None:
        write_metadata(self.path, info)


def bagfile_information(file_name: str, topics, start: Optional[int], end: Optional[int],
                        final: bool) -> dict:
    """rosbag2 Jazzy's ``rosbag2_bagfile_information`` for one MCAP file; ``topics``:
    (name, type, Qos, message count) each; ``final`` False marks the bag as still being
    written (custom_data ``hand_grip.finished: "false"``)."""
    start = start or 0
    duration = (end - start) if end is not None else 0
    total = sum(count for *_, count in topics)
    info = {
        "version": ROSBAG2_METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": name, "type": kind, "serialization_format": "cdr",
                                "offered_qos_profiles": [qos.profile()],
                                "type_description_hash": type_hash(kind)},
             "message_count": count}
            for name, kind, qos, count in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name,
                   "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration},
                   "message_count": total}],
        "custom_data": None,
        "ros_distro": "jazzy",
    }
    if not final:
        # not a rosbag2 key: rosbag2 ignores unknown custom_data entries; tells readers the
        # bag was still being written when this metadata was saved
        info["custom_data"] = {"hand_grip.finished": "false"}
    return info


def write_metadata(bag_dir: Path, info: dict) -> None:
    """Replace ``bag_dir/metadata.yaml`` atomically."""
    tmp = Path(bag_dir) / (METADATA_FILE + ".tmp")
    tmp.write_text(_yaml({"rosbag2_bagfile_information": info}))
    os.replace(tmp, Path(bag_dir) / METADATA_FILE)


def rosbag2_record(info: dict) -> dict:
    """The MCAP metadata record ``rosbag2`` as rosbag2_storage_mcap's update_metadata() writes
    it at close; without it rosbag2 reads the channels' offered_qos_profiles in the pre-Jazzy
    (version 8) format."""
    return {"serialized_metadata": _yaml(info)}


def _yaml(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False, width=1000)


# ---------------------------------------------------------------- reader

@dataclass
class RecordedMessage:
    topic: str
    type: str
    log_time: int
    data: bytes
    qos: Qos
    schema: str = ""      # the ros2msg definition the bag recorded for the type

    def decode(self):
        """The message: the generated class when the bag's schema is today's definition, else
        (a bag of an older interface version) decoded with the bag's own schema by rosbags, an
        object with that version's fields."""
        if not self.schema or self.schema == _current_definition(self.type):
            return deserialize_message(self.data, message_class(self.type))
        return _recorded_typestore(self.type, self.schema).deserialize_cdr(self.data, self.type)


_DEFINITIONS: dict = {}
_TYPESTORES: dict = {}


def _current_definition(name: str) -> str:
    if name not in _DEFINITIONS:
        try:
            _DEFINITIONS[name] = message_definition(name)
        except (LookupError, OSError, ImportError):
            _DEFINITIONS[name] = None
    return _DEFINITIONS[name]


def _recorded_typestore(name: str, schema: str):
    """A rosbags typestore holding ``name`` as ``schema`` defines it (with its dependencies)."""
    key = (name, schema)
    if key not in _TYPESTORES:
        from rosbags.typesys import Stores, get_typestore, get_types_from_msg  # noqa: PLC0415

        store = get_typestore(Stores.EMPTY)
        types = {}
        for part in [name + "\n" + schema.split(SEPARATOR)[0]] + schema.split(SEPARATOR)[1:]:
            head, _, body = part.strip("\n").partition("\n")
            kind = head[len("MSG: "):].strip() if head.startswith("MSG: ") else head.strip()
            types.update(get_types_from_msg(body, kind))
        store.register(types)
        _TYPESTORES[key] = store
    return _TYPESTORES[key]


@dataclass
class BagContents:
    """What :func:`read_bag` found.  ``finished`` is False for a file without its footer."""

    mcap_path: Path
    messages: list = field(default_factory=list)
    topics: dict = field(default_factory=dict)   # topic -> (type, Qos)
    finished: bool = False
    error: str = ""

    def of(self, topic: str) -> list:
        return [m for m in self.messages if m.topic == topic]

    def decoded(self, topic: str) -> list:
        return [m.decode() for m in self.of(topic)]

    def of_type(self, type_name: str) -> list:
        """The messages of type ``pkg/msg/Type``, whatever namespace their topic was in (a
        node in ``/right`` records ``/right/hand_grip/evaluations``)."""
        return [m for m in self.messages if m.type == type_name]

    def decoded_type(self, type_name: str) -> list:
        return [m.decode() for m in self.of_type(type_name)]


def find_mcap(path) -> Path:
    """The .mcap file of a bag directory (or the path itself if it is an .mcap file)."""
    path = Path(path)
    if path.is_file():
        return path
    meta = path / METADATA_FILE
    if meta.exists():
        info = (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})
        for rel in info.get("relative_file_paths", []):
            if (path / rel).exists():
                return path / rel
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"{path}: no .mcap file (not a bag directory?)")
    return files[0]


def read_bag(path) -> BagContents:
    """Read a whole bag (finished or not) into memory."""
    contents = BagContents(find_mcap(path))
    contents.messages = list(_scan(contents))
    return contents


def iter_records(contents: BagContents) -> Iterator:
    """The Schema, Channel and Message records of a bag's MCAP file in file order, read
    linearly up to the data end (finished file) or the last complete record (a killed writer);
    sets ``contents.finished`` and ``contents.error``."""
    with open(contents.mcap_path, "rb") as f:
        try:
            for record in StreamReader(f, record_size_limit=1 << 31).records:
                if isinstance(record, (Schema, Channel, Message)):
                    yield record
                elif isinstance(record, DataEnd):
                    contents.finished = True
                    break
        except Exception as exc:  # truncated or half-written last record: keep what came before
            contents.error = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def _scan(contents: BagContents) -> Iterator[RecordedMessage]:
    schemas, channels = {}, {}
    for record in iter_records(contents):
        if isinstance(record, Schema):
            schemas[record.id] = (record.name, record.data.decode("utf-8", "replace"))
        elif isinstance(record, Channel):
            qos = Qos.from_profiles(record.metadata.get("offered_qos_profiles", ""))
            name, schema = schemas.get(record.schema_id, ("", ""))
            channels[record.id] = (record.topic, name, qos, schema)
            contents.topics.setdefault(record.topic, (name, qos))
        else:
            topic, name, qos, schema = channels[record.channel_id]
            yield RecordedMessage(topic, name, record.log_time, record.data, qos, schema)
