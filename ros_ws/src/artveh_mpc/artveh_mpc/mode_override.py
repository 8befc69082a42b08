"""The mpc node's ``mode_override`` parameter (ROS-free)."""
from __future__ import annotations

__all__ = ["parse_mode_override"]


def parse_mode_override(text: str) -> tuple[str | None, int | None]:
    """The node's ``mode_override`` parameter.

    Accepted: ``""`` (none: the scenario decides), ``"switching"``, ``"open_loop"``,
    ``"single"`` (the scenario's index) and ``"single:N"``.

    Returns:
        (kind or None, index or None).

    Raises:
        ValueError: Anything else.
    """
    s = text.strip()
    if not s:
        return None, None
    if s in ("switching", "open_loop", "single"):
        return s, None
    if s.startswith("single:"):
        try:
            n = int(s.split(":", 1)[1])
        except ValueError:
            raise ValueError(f"mode_override {text!r}: 'single:N' needs an integer N") from None
        return "single", n
    raise ValueError(f"mode_override must be '', 'switching', 'single', 'single:N' or 'open_loop', got {text!r}")
