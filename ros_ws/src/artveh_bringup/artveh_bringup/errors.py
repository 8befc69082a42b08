"""The exit codes of the command lines and the error that carries one (design.md)."""
from __future__ import annotations

__all__ = ["EXIT_OK", "EXIT_INVALID", "EXIT_NODE_FAILED", "EXIT_INTERRUPTED", "EXIT_TERMINATED", "RunError"]

#: The run completed (its summary says how it ended).
EXIT_OK = 0
#: Invalid input: nothing was started.
EXIT_INVALID = 2
#: A node failed (or the graph did not connect, or simulation time stalled).
EXIT_NODE_FAILED = 3
#: Interrupted by the user (SIGINT), as a shell reports it.
EXIT_INTERRUPTED = 130
#: Terminated (SIGTERM), as a shell reports it.
EXIT_TERMINATED = 143


class RunError(Exception):
    """A run could not be done; ``code`` is the exit code (2 invalid input, 3 node failure)."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code
