"""The scenario's world as a visualization_msgs/MarkerArray (obstacles, reference, goal).

Published latched by the plant so that a bag opens usefully in Foxglove or RViz.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from artveh_model.scenario import Scenario


def _line_strip(ns: str, mid: int, coords: np.ndarray, rgba: tuple[float, float, float, float],
                width: float) -> Marker:
    m = Marker(ns=ns, id=mid, type=Marker.LINE_STRIP, action=Marker.ADD)
    m.header.frame_id = "map"
    m.pose.orientation.w = 1.0
    m.scale.x = width
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    m.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in coords]
    return m


def world_markers(scenario: Scenario) -> MarkerArray:
    """Markers for every obstacle outline, the reference path and the goal."""
    markers: list[Marker] = []
    for i, geom in enumerate(scenario.obstacle_geometries()):
        coords = np.asarray(geom.exterior.coords if geom.geom_type == "Polygon" else geom.coords)
        markers.append(_line_strip("obstacles", i, coords, (0.8, 0.2, 0.2, 1.0), 0.08))
    if scenario.reference is not None:
        markers.append(_line_strip("reference", 0, scenario.reference_polyline(0.5), (0.2, 0.4, 1.0, 1.0), 0.05))
    if scenario.goal is not None:
        g = Marker(ns="goal", id=0, type=Marker.CYLINDER, action=Marker.ADD)
        g.header.frame_id = "map"
        g.pose.position.x, g.pose.position.y = scenario.goal.x, scenario.goal.y
        g.pose.orientation.w = 1.0
        g.scale.x = g.scale.y = 2.0 * scenario.goal.tolerance
        g.scale.z = 0.1
        g.color.g, g.color.a = 0.8, 0.6
        markers.append(g)
    return MarkerArray(markers=markers)
