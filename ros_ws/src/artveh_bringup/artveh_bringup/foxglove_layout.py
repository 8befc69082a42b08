"""The shipped Foxglove layout (``foxglove/artveh_layout.json``), built with the SDK's layout types.

    python -m artveh_bringup.foxglove_layout > ros_ws/src/artveh_bringup/foxglove/artveh_layout.json

regenerates the file (a test keeps it equal to :func:`layout_json`). The layout (README
"Live view and Foxglove" describes each panel) works the same with a bag and with the live
view: every topic it names is in the contract's topic table, and the 3D panel renders in
``map`` with the frames of ``/tf`` (the recorder's and the live view's).

Panels, left to right:

* **3D** (fixed and display frame ``map``, top-down, following ``front_body``): obstacles,
  reference and goal (``/world/markers``), both bodies' outline (``/vehicle/footprint``), the
  range sensor's returns (``/scan``, in ``front_body``), the path to follow
  (``/planner/path``), the MPC's predicted front-body path (``/mpc/predicted_path``), and the
  frames ``map``, ``front_body``, ``rear_body``, ``articulation_joint``.
* **Plots**: tracking errors e_d [m] and e_h [rad] (``/converter/error_state``); articulation
  gamma [rad] (``/vehicle/joint_states``) with the commanded rate gamma_dot [rad/s]
  (``/vehicle/cmd_articulation``); the active controller (``/mpc/mode``); slip beta (front)
  and alpha (rear) [rad] (``/vehicle/slip``).
* **Diagnostics**: the planner's status (``/planner/status``: mode, distance to goal...), the
  MPC's (``/mpc/diagnostics``: solver status, iterations, solve time, slack, fallback) and the
  plant's (``/plant/diagnostics``: clearance, collision, end reason).
"""
from __future__ import annotations

import json
import sys
from typing import Any

import foxglove.layouts as fl

__all__ = ["TOPICS_USED", "layout", "layout_json"]

#: Colours of the 3D panel's layers (CSS hex).
_FOOTPRINT, _PATH, _PREDICTED, _SCAN = "#f5a623", "#4a90e2", "#d0021b", "#7ed321"


def _plot(title: str, series: list[tuple[str, str]], y_label: str) -> fl.PlotPanel:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=path, label=label, timestamp_method="receiveTime") for path, label in series],
        show_legend=True, legend_display="floating", y_axis_label=y_label, is_synced=True))


def layout() -> fl.Layout:
    """The artveh layout (module docstring)."""
    three_d = fl.ThreeDeePanel(title="Vehicle in map", config=fl.ThreeDeeConfig(
        fixed_frame="map", follow_tf="front_body", follow_mode="follow-position",
        camera_state=fl.ThreeDeeCameraState(perspective=False, distance=40.0),
        scene=fl.BaseRendererSceneSettings(transforms=fl.BaseRendererTransforms(show_label=True, axis_size=0.6)),
        layers={"grid": fl.BaseRendererGridLayerSettings(layer_id="foxglove.Grid", frame_id="map", size=200.0,
                                                         divisions=40.0)},
        topics={
            "/world/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True),
            "/vehicle/footprint": fl.BaseRendererRosPolygonTopicSettings(visible=True, color=_FOOTPRINT,
                                                                         line_width=0.05),
            "/scan": fl.BaseRendererLaserScanTopicSettings(visible=True, point_size=4.0, color_mode="flat",
                                                           flat_color=_SCAN, decay_time=0.0),
            "/planner/path": fl.BaseRendererPosesTopicSettings(visible=True, type="line", line_width=0.05,
                                                               gradient=(_PATH, _PATH)),
            "/mpc/predicted_path": fl.BaseRendererPosesTopicSettings(visible=True, type="line", line_width=0.08,
                                                                     gradient=(_PREDICTED, _PREDICTED)),
        }))
    plots = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=_plot("Tracking errors", [("/converter/error_state.vector.x", "e_d [m]"),
                                                        ("/converter/error_state.vector.y", "e_h [rad]")], "error")),
        fl.SplitItem(content=_plot("Articulation", [("/vehicle/joint_states.position[0]", "gamma [rad]"),
                                                     ("/vehicle/cmd_articulation.velocity[0]",
                                                      "commanded gamma_dot [rad/s]")], "rad, rad/s")),
        fl.SplitItem(content=_plot("Controller", [("/mpc/mode.data", "active controller")], "mode")),
        fl.SplitItem(content=_plot("Slip", [("/vehicle/slip.vector.x", "beta, front [rad]"),
                                            ("/vehicle/slip.vector.y", "alpha, rear [rad]")], "rad")),
    ])
    diagnostics = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=fl.DiagnosticsDetailPanel(title="Planner status", config=fl.DiagnosticsDetailConfig(
            topic_to_render="/planner/status", selected_hardware_id="artveh", selected_name="planner",
            numeric_precision=3))),
        fl.SplitItem(content=fl.DiagnosticsDetailPanel(title="MPC diagnostics", config=fl.DiagnosticsDetailConfig(
            topic_to_render="/mpc/diagnostics", selected_hardware_id="artveh_mpc", selected_name="mpc",
            numeric_precision=4))),
        fl.SplitItem(content=fl.DiagnosticsSummaryPanel(title="Plant", config=fl.DiagnosticsSummaryConfig(
            topic_to_render="/plant/diagnostics", sort_by_level=True))),
    ])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=2, content=three_d),
        fl.SplitItem(proportion=1.2, content=plots),
        fl.SplitItem(proportion=1, content=diagnostics),
    ]))


#: Every topic the layout reads.
TOPICS_USED: tuple[str, ...] = (
    "/world/markers", "/vehicle/footprint", "/scan", "/planner/path", "/mpc/predicted_path",
    "/converter/error_state", "/vehicle/joint_states", "/vehicle/cmd_articulation", "/mpc/mode", "/vehicle/slip",
    "/planner/status", "/mpc/diagnostics", "/plant/diagnostics",
)


def layout_json() -> str:
    """The layout as the shipped file holds it (indented JSON, a final newline)."""
    data: Any = json.loads(layout().to_json())
    return json.dumps(data, indent=2) + "\n"


if __name__ == "__main__":
    sys.stdout.write(layout_json())
