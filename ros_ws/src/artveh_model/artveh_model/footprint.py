"""Body outlines (footprints) of the articulated vehicle as shapely polygons.

Each body is a rectangle of the vehicle width centred on its centre P_i and reaching back
to the joint: the front rectangle spans P1 +- l1 along theta1 (its rear edge is centred on
the joint), the rear spans P2 +- l2 along theta2 (its front edge is centred on the joint).
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .kinematics import _state, rear_pose, rear_poses
from .params import VehicleParams

__all__ = ["body_corners", "body_polygons", "vehicle_footprint", "rectangle"]


def rectangle(cx: float, cy: float, heading: float, half_length: float, half_width: float) -> Polygon:
    """Oriented rectangle.

    Args:
        cx: Centre x [m].
        cy: Centre y [m].
        heading: Direction of the long axis [rad].
        half_length: Half extent along the heading [m].
        half_width: Half extent across the heading [m].

    Returns:
        A counter-clockwise shapely Polygon.
    """
    c, s = math.cos(heading), math.sin(heading)
    pts = []
    for a, b in ((half_length, -half_width), (half_length, half_width),
                 (-half_length, half_width), (-half_length, -half_width)):
        pts.append((cx + a * c - b * s, cy + a * s + b * c))
    return Polygon(pts)


def body_polygons(x: ArrayLike, p: VehicleParams) -> tuple[Polygon, Polygon]:
    """Rectangles of the front and the rear body.

    Args:
        x: State [x1, y1, theta1, gamma] (m, m, rad, rad).
        p: Vehicle parameters (l1, l2, width).

    Returns:
        (front, rear): front is 2 l1 x W centred on P1 along theta1, rear is 2 l2 x W centred
        on P2 along theta2; both edges nearest the joint are centred on it.
    """
    xs = _state(x)
    hw = 0.5 * p.width
    front = rectangle(float(xs[0]), float(xs[1]), float(xs[2]), p.l1, hw)
    x2, y2, th2 = rear_pose(xs, p)
    rear = rectangle(float(x2), float(y2), float(th2), p.l2, hw)
    return front, rear


def vehicle_footprint(x: ArrayLike, p: VehicleParams) -> BaseGeometry:
    """Union of both body rectangles.

    The rectangles always share the joint (and overlap around it when gamma != 0), so the
    union is a single Polygon in practice.

    Args:
        x: State [x1, y1, theta1, gamma] (m, m, rad, rad).
        p: Vehicle parameters.

    Returns:
        A shapely geometry (a Polygon).
    """
    front, rear = body_polygons(x, p)
    return front.union(rear)


def body_corners(states: ArrayLike, p: VehicleParams) -> NDArray[np.float64]:
    """Corners of both body rectangles of many states (vectorised :func:`body_polygons`).

    Args:
        states: (S, 4) states [x1, y1, theta1, gamma] (m, m, rad, rad).
        p: Vehicle parameters.

    Returns:
        (S, 8, 2) corners [m]: the front body's four (front-right, front-left, rear-left,
        rear-right, as :func:`rectangle` orders them), then the rear body's four.
    """
    st = np.asarray(states, dtype=np.float64).reshape(-1, 4)
    hw = 0.5 * p.width
    x, y, th, g = st[:, 0], st[:, 1], st[:, 2], st[:, 3]
    x2, y2, th2 = rear_poses(x, y, th, g, p)
    out = np.empty((len(st), 8, 2))
    for body, (cx, cy, h, half) in enumerate(((x, y, th, p.l1), (x2, y2, th2, p.l2))):
        c, s = np.cos(h), np.sin(h)
        for k, (a, b) in enumerate(((half, -hw), (half, hw), (-half, hw), (-half, -hw))):
            out[:, 4 * body + k, 0] = cx + a * c - b * s
            out[:, 4 * body + k, 1] = cy + a * s + b * c
    return out
