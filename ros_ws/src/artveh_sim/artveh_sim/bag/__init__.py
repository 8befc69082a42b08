"""The bag layer (ROS-free): topic table, QoS, CDR stamps, writer, reader, recovery.

Modules, each importing only those listed before it (no cycle)::

    topics      the contract's topic table: TOPICS, topic(), published_by(), RECORDED, DERIVED
    errors      BagError, BagReadError, BagWriterError
    cdr         STAMPED_TYPES, cdr_leading_stamp_ns() (a stamp from CDR bytes)
    qos         make_qos(), qos_to_dicts(), parse_qos(): QoS as rosbag2 stores it
    typestore   jazzy_typestore(), MessageDecoder (Jazzy types + the bag's definitions)
    tf          TfDeriver: /tf and /tf_static (tf2_msgs) from odometry and articulation
    writer      Rosbag2McapWriter: a rosbag2 directory with one zstd MCAP file
    reader      read_raw_bag() -> RawBag: channels, raw messages, attachments, metadata
    recovery    recover_bag(): a complete copy of a bag whose writer was killed
    fingerprint fingerprint(), compare_prints(): a run's behaviour per topic, and two compared
    timeline    TimelineRecorder, tick_offsets(): when each message of a tick was sent

This package imports only the topic table eagerly (the orchestrator and nodes import it;
mcap and rosbags load with the modules that need them). The analysis view of a run
(numpy series) is :mod:`artveh_sim.analysis`, built on :mod:`.reader`.
"""

from __future__ import annotations

from .topics import DERIVED, RECORDED, TOPICS, TopicSpec, published_by, topic

__all__ = ["DERIVED", "RECORDED", "TOPICS", "TopicSpec", "published_by", "topic"]
