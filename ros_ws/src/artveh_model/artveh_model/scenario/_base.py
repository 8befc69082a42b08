"""What every scenario model shares: the strict base model, keyed errors, schedule checks."""
from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from .limits import MAX_COORD, MAX_POINTS

_HALF_PI = math.pi / 2.0
_TWO_PI = 2.0 * math.pi
# Tolerance of "control_period is an integer multiple of sim_step" [s].
_MULTIPLE_TOL = 1e-9


class _KeyedError(ValueError):
    """A validator problem that belongs to a sub-key of the model that raised it.

    Model validators see the whole model, but the message must name the offending key; the
    key (relative to the model) travels with the exception and is appended to pydantic's
    location when the error is formatted.
    """

    def __init__(self, key: tuple[str | int, ...], message: str) -> None:
        super().__init__(message)
        self.key = key


class _Model(BaseModel):
    """Base of every scenario model: unknown keys forbidden, immutable, strict, finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def _tuple_to_list(v: Any) -> Any:
    # Strict mode accepts only lists for list fields; Python callers often pass tuples.
    return list(v) if isinstance(v, tuple) else v


_Seq = BeforeValidator(_tuple_to_list)

Coordinate = Annotated[float, Field(ge=-MAX_COORD, le=MAX_COORD)]
Point2 = Annotated[list[Coordinate], _Seq, Field(min_length=2, max_length=2, description="[x, y] in m")]
#: A list of points (a polygon, a wall, a waypoint path), at most ``MAX_POINTS`` of them.
Points = Annotated[list[Point2], _Seq, Field(max_length=MAX_POINTS)]


def _check_schedule(points: list[Any], what: str) -> None:
    if not points:
        raise ValueError(f"{what} schedule needs at least one breakpoint")
    if points[0].t != 0.0:
        raise _KeyedError((0, "t"), f"the first breakpoint must be at t = 0, got {points[0].t!r}")
    for i in range(1, len(points)):
        if not points[i].t > points[i - 1].t:
            raise _KeyedError(
                (i, "t"),
                f"times must strictly increase: {points[i].t!r} after {points[i - 1].t!r}",
            )


def _check_distinct_consecutive(points: list[list[float]]) -> None:
    for i in range(1, len(points)):
        if points[i] == points[i - 1]:
            raise _KeyedError((i,), f"point {points[i]!r} repeats the previous point")


# ----------------------------------------------------------------------------- vehicle, initial
