"""``hand-grip bag recover BAG``: an unfinished bag (its writer was killed) rewritten as a
complete one (issue 12).

A killed writer leaves an MCAP file without summary, footer and end magic: seeking readers
(rosbags, mcap's seeking reader, ``ros2 bag``) refuse it and its ``metadata.yaml`` counts only
what the last flush saw.  Recovery reads the file linearly (:func:`recorder.iter_records`: every
complete record up to a torn last one), writes every schema, channel (with its metadata) and
message again, unchanged, into a new MCAP file with chunk indexes, summary, footer and the
``rosbag2`` metadata record, checks it reads back the same, puts it in place of the old file and
writes ``metadata.yaml`` with the true counts and no "unfinished" mark.
"""
from __future__ import annotations

import os
from pathlib import Path

from mcap.records import Channel, Schema
from mcap.writer import CompressionType, Writer

from .recorder import (BagContents, Qos, bagfile_information, find_mcap, iter_records,
                       read_bag, rosbag2_record, write_metadata)

LIBRARY = "hand_grip_node recover (mcap python)"


def recover(path) -> dict:
    """Rewrite the bag at ``path`` (its directory) as a finished bag; returns a summary.
    A finished bag is left as it is."""
    bag_dir = Path(path)
    if not bag_dir.is_dir():
        raise NotADirectoryError(f"{bag_dir}: not a bag directory")
    source = find_mcap(bag_dir)
    contents = BagContents(source)
    records = list(iter_records(contents))
    if contents.finished:
        return {"bag": str(bag_dir), "recovered": False, "note": "already finished"}

    tmp = source.with_name(source.name + ".recovering")
    topics, counts, times = {}, {}, []
    with open(tmp, "wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library=LIBRARY)
        schema_ids, channel_ids, schema_names = {}, {}, {}
        for record in records:
            if isinstance(record, Schema):
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding,
                                                               record.data)
                schema_names[record.id] = record.name
            elif isinstance(record, Channel):
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids[record.schema_id],
                    dict(record.metadata))
                qos = Qos.from_profiles(record.metadata.get("offered_qos_profiles", ""))
                topics[record.id] = (record.topic, schema_names[record.schema_id], qos)
                counts.setdefault(record.id, 0)
            else:
                writer.add_message(channel_ids[record.channel_id], record.log_time, record.data,
                                   record.publish_time, record.sequence)
                counts[record.channel_id] += 1
                times.append(record.log_time)
        info = bagfile_information(
            source.name, [(*topics[cid], counts[cid]) for cid in topics],
            min(times, default=None), max(times, default=None), final=True)
        writer.add_metadata("rosbag2", rosbag2_record(info))
        writer.finish()
    check = read_bag(tmp)
    if not check.finished or len(check.messages) != sum(counts.values()):
        tmp.unlink()
        raise RuntimeError(f"{source}: the rewritten file did not read back whole "
                           f"({len(check.messages)} of {sum(counts.values())} messages)")
    os.replace(tmp, source)
    write_metadata(bag_dir, info)
    return {"bag": str(bag_dir), "recovered": True, "file": str(source),
            "messages": sum(counts.values()),
            "topics": {topics[cid][0]: counts[cid] for cid in topics},
            "torn_tail": contents.error or "none (the file ended on a complete record)"}
