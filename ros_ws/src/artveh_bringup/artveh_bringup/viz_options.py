"""The live view's address: defaults and what counts as this machine only (pure, no SDK import)."""
from __future__ import annotations

import ipaddress

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "is_loopback"]

#: The live view binds this machine only unless told otherwise (``--viz-host``, ``host``).
DEFAULT_HOST = "127.0.0.1"
#: Foxglove's usual WebSocket port (foxglove_bridge's default too).
DEFAULT_PORT = 8765


def is_loopback(host: str) -> bool:
    """Whether binding ``host`` serves this machine only (``127.0.0.0/8``, ``::1``, ``localhost``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
