"""Message types of a bag: the rosbags typestore of ROS 2 Jazzy, plus the bag's own definitions.

The writer takes definitions and RIHS01 hashes from :func:`jazzy_typestore` (the hashes
rclpy reports for the standard messages). A reader decodes with :class:`MessageDecoder`:
the Jazzy types, and for a type Jazzy does not have, the complete definition the bag
embeds in its channel's schema (``ros2msg``, dependencies included).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

__all__ = ["MessageDecoder", "jazzy_typestore"]

_TYPESTORE: Typestore | None = None


def jazzy_typestore() -> Typestore:
    """The shared rosbags typestore of ROS 2 Jazzy (created once; never register into it)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


class MessageDecoder:
    """CDR bytes -> rosbags message objects.

    Args:
        definitions: ``(msgtype, ros2msg definition)`` of the bag's channels; those of types
            the Jazzy store lacks are parsed (rosbags' ``.msg`` parser reads the whole
            concatenated definition) and registered in a store of this decoder's own.
            A definition that does not parse leaves its type undecodable.
    """

    def __init__(self, definitions: Iterable[tuple[str, str]] = ()) -> None:
        base = jazzy_typestore()
        missing: dict[str, Any] = {}
        for msgtype, text in definitions:
            if msgtype and text and msgtype not in base.types and msgtype not in missing:
                try:
                    parsed = get_types_from_msg(text, msgtype)
                except Exception:  # noqa: BLE001 - decoding that type fails later, per message
                    continue
                # dependencies Jazzy has keep Jazzy's definition
                missing.update({k: v for k, v in parsed.items() if k not in base.types})
        self.store = base
        if missing:
            store = get_typestore(Stores.ROS2_JAZZY)
            try:
                store.register(missing)
                self.store = store
            except Exception:  # noqa: BLE001 - the known types stay decodable
                pass

    def decode(self, msgtype: str, data: bytes) -> Any:
        """Deserialise one CDR message (raises on unknown types and bad data)."""
        return self.store.deserialize_cdr(data, msgtype)
