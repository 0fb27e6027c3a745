"""A recording as a rosbag2 directory: ``metadata.yaml`` beside the ``.mcap``, as rosbag2 does.

ros2 bag (Jazzy, metadata version 9) keeps, for each topic, the QoS its publishers offered and
the type's RIHS01 hash twice: in the MCAP channel's metadata (keys ``offered_qos_profiles``, a
YAML list, and ``topic_type_hash``) and in ``metadata.yaml``, with message counts, start time
and duration. The recorder gives each channel that metadata (:func:`channel_metadata`);
:func:`write_metadata` scans the MCAP file (also one whose writer was killed) and writes the
directory's ``metadata.yaml`` from it, so ``ros2 bag info/play DIR`` and
``rosbags.rosbag2.Reader(DIR)`` open the directory, and mcap readers still open the file.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Iterable, Iterator

import yaml
from mcap.exceptions import InvalidMagic, McapError
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

METADATA_FILE = "metadata.yaml"
VERSION = 9  # rosbag2 metadata version of Jazzy (QoS enums as lower-case names)
ROS_DISTRO = "jazzy"
#: RMW_DURATION_INFINITE as rosbag2 writes it, for a QoS duration left at its default (0).
INFINITE = {"sec": 9223372036, "nsec": 854775807}


def _duration(d) -> dict[str, int]:
    ns = d.nanoseconds
    return dict(INFINITE) if ns == 0 else {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def qos_dict(qos) -> dict:
    """One rclpy QoSProfile as a rosbag2 v9 ``offered_qos_profiles`` entry."""
    return {
        "history": qos.history.name.lower(),
        "depth": int(qos.depth),
        "reliability": qos.reliability.name.lower(),
        "durability": qos.durability.name.lower(),
        "deadline": _duration(qos.deadline),
        "lifespan": _duration(qos.lifespan),
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(qos.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions),
    }


def channel_metadata(offered: Iterable, type_hash: str) -> dict[str, str]:
    """The MCAP channel metadata rosbag2 writes: offered QoS profiles (YAML), type hash."""
    text = yaml.safe_dump([qos_dict(q) for q in offered], sort_keys=False).strip()
    return {"offered_qos_profiles": text, "topic_type_hash": type_hash}


def records(path: Path) -> Iterator[object]:
    """The records of an MCAP file in order, up to the last complete one.

    A file whose writer was killed has no summary and may end in a truncated record: everything
    before it is complete and returned.
    """
    with open(path, "rb") as fh:
        try:
            yield from StreamReader(fh, skip_magic=False).records
        except InvalidMagic as exc:
            raise ValueError(f"{path}: not an MCAP file") from exc
        except (McapError, EOFError, ValueError):
            return  # a truncated tail (the writer was killed)


def _scan(mcap: Path) -> tuple[dict[int, Channel], dict[int, str], dict[int, int], list[int]]:
    """Channels, type names, message counts and [first, last] log time (ns) of an MCAP file."""
    from mcap.records import Schema

    channels: dict[int, Channel] = {}
    types: dict[int, str] = {}
    schemas: dict[int, str] = {}
    counts: dict[int, int] = {}
    span: list[int] = []
    for r in records(mcap):
        if isinstance(r, Schema):
            schemas[r.id] = r.name
        elif isinstance(r, Channel):
            channels[r.id] = r
            types[r.id] = schemas.get(r.schema_id, "")
            counts.setdefault(r.id, 0)
        elif isinstance(r, Message) and r.channel_id in channels:
            counts[r.channel_id] += 1
            span = (
                [min(span[0], r.log_time), max(span[1], r.log_time)] if span else [r.log_time] * 2
            )
    return channels, types, counts, span


def write_metadata(mcap: Path, custom: dict[str, str] | None = None) -> Path:
    """Write ``metadata.yaml`` (rosbag2 v9) for ``mcap`` into its directory; return its path.

    ``custom`` (str -> str) goes into ``custom_data``. The file is replaced atomically.
    """
    mcap = Path(mcap)
    channels, types, counts, span = _scan(mcap)
    start, duration = (span[0], span[1] - span[0]) if span else (0, 0)
    total = sum(counts.values())
    topics = []
    for cid, ch in channels.items():
        offered = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "")) or []
        topics.append(
            {
                "topic_metadata": {
                    "name": ch.topic,
                    "type": types[cid],
                    "serialization_format": ch.message_encoding,
                    "offered_qos_profiles": offered,
                    "type_description_hash": ch.metadata.get("topic_type_hash", ""),
                },
                "message_count": counts[cid],
            }
        )
    info = {
        "version": VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": topics,
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [mcap.name],
        "files": [
            {
                "path": mcap.name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": total,
            }
        ],
        "custom_data": dict(custom or {}),
        "ros_distro": ROS_DISTRO,
    }
    out = mcap.parent / METADATA_FILE
    text = io.StringIO()
    yaml.safe_dump({"rosbag2_bagfile_information": info}, text, sort_keys=False)
    tmp = out.with_suffix(".yaml.tmp")
    tmp.write_text(text.getvalue())
    tmp.replace(out)
    return out
