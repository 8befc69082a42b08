"""Recovery of a bag whose writer was killed: a complete, indexed copy (ROS-free)."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import BagReadError, BagWriterError
from .reader import read_raw_bag
from .writer import Rosbag2McapWriter

__all__ = ["recover_bag"]


def recover_bag(path: str | os.PathLike[str], output: str | os.PathLike[str] | None = None) -> Path:
    """Rewrite a bag whose writer was killed into a complete, indexed bag.

    Reads every complete record of the (summary-less, possibly truncated) .mcap linearly and
    writes a new bag with the same schemas, channels, messages (in file order), attachments
    and metadata records, a summary, and a matching metadata.yaml.

    Args:
        path: The damaged bag directory.
        output: The new bag directory (must not exist or be empty); default
            ``<path>.recovered`` next to it.

    Returns:
        The new bag directory.

    Raises:
        BagWriterError: Nothing readable, or the output cannot be written.
    """
    src = Path(path)
    dst = Path(output) if output is not None else src.with_name(src.name + ".recovered")
    try:
        raw = read_raw_bag(src)
    except BagReadError as exc:
        raise BagWriterError(str(exc)) from None
    custom: dict[str, str] = {}
    meta = raw.metadata.get("artveh")
    if meta:
        custom = {"artveh.scenario": meta.get("name", ""), "artveh.seed": meta.get("seed", "")}
    with Rosbag2McapWriter(dst, custom_data=custom) as w:
        for att in raw.attachments:
            w.add_attachment(att.name, att.data, att.media_type, att.log_time)
        for name, rec in raw.metadata.items():
            if name != "rosbag2":  # the writer adds its own at close
                w.add_metadata(name, rec)
        for ch in raw.channels.values():
            w.add_topic(ch.topic, ch.msgtype, ch.offered_qos, msgdef=ch.msgdef or None,
                        type_hash=ch.type_hash or None)
        for m in raw.messages:
            w.write(m.topic, m.data, m.log_time, publish_time_ns=m.publish_time)
    return dst
