"""Issue 17: the shipped Foxglove layout is the generated one and reads only topics and fields that exist."""
from __future__ import annotations

import json
import re
from pathlib import Path

from artveh_bringup.foxglove_layout import TOPICS_USED, layout_json
from artveh_sim.bag.topics import topic
from artveh_sim.bag.typestore import jazzy_typestore

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "ros_ws" / "src" / "artveh_bringup" / "foxglove" / "artveh_layout.json"


def _panels(node: dict) -> list[dict]:
    if node.get("type") == "panel":
        return [node]
    return [p for item in node.get("items", []) for p in _panels(item["content"])]


def test_shipped_layout_is_the_generated_one() -> None:
    assert SHIPPED.read_text() == layout_json(), "regenerate: python -m artveh_bringup.foxglove_layout > " + str(SHIPPED)


def test_layout_panels_read_existing_topics_and_fields() -> None:
    data = json.loads(SHIPPED.read_text())
    assert data["version"] == 1
    panels = _panels(data["content"])
    kinds = [p["panelType"] for p in panels]
    assert kinds.count("ThreeDee") == 1 and kinds.count("Plot") == 4
    assert kinds.count("DiagnosticsDetail") + kinds.count("DiagnosticsSummary") == 3
    three_d = next(p for p in panels if p["panelType"] == "ThreeDee")["config"]
    assert three_d["fixedFrame"] == "map"
    assert set(three_d["topics"]) == {"/world/markers", "/vehicle/footprint", "/scan", "/planner/path",
                                      "/mpc/predicted_path"}
    used = set(three_d["topics"])
    types = jazzy_typestore().types
    for p in panels:
        cfg = p["config"]
        if p["panelType"] == "Plot":
            for series in cfg["paths"]:
                m = re.fullmatch(r"(/[a-z_/]+)\.([a-z_.\[\]0-9]+)", series["value"])
                assert m, series["value"]
                name, fields = m.groups()
                used.add(name)
                cls = types[topic(name).msgtype]
                for f in re.sub(r"\[\d+\]", "", fields).split("."):  # every field exists in the type
                    assert f in cls.__dataclass_fields__, (series["value"], f)
                    hint = cls.__dataclass_fields__[f].type
                    nested = hint if isinstance(hint, str) else getattr(hint, "__name__", "")
                    key = next((k for k in types if k.replace("/", "__") == nested), None)
                    cls = types[key] if key else cls
        elif p["panelType"].startswith("Diagnostics"):
            used.add(cfg["topicToRender"])
            assert topic(cfg["topicToRender"]).msgtype == "diagnostic_msgs/msg/DiagnosticArray"
    assert used == set(TOPICS_USED)
    for name in used:
        topic(name)  # in the contract's table (so recorded and served by the live view)
