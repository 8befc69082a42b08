"""The typed diagnostics codec: what is encoded is decoded to the same typed value."""
from __future__ import annotations

import math

import pytest

from artveh_model.diagnostics import MPC, PLANNER, PLANT, SCHEMAS, Key, StatusSchema, schema_for_topic


def test_round_trip_of_every_type_and_the_formats_nodes_publish() -> None:
    values = {"tick": 12, "collision": True, "clearance_front": math.inf, "clearance_rear": 0.1234564,
              "finished": False, "end": "goal", "rejected_commands": 0}
    pairs = PLANT.encode(values)
    assert pairs == [("tick", "12"), ("collision", "true"), ("clearance_front", "inf"),
                     ("clearance_rear", "0.123456"), ("finished", "false"), ("end", "goal"),
                     ("rejected_commands", "0")]
    decoded = PLANT.decode(pairs)
    assert decoded.values == {**values, "clearance_rear": 0.123456}
    assert not decoded.unparsed and not decoded.unknown
    assert MPC.encode({"slack": 1.23456789e-7, "solve_cpu_ms": 0.12345}) == [("solve_cpu_ms", "0.1235"),
                                                                              ("slack", "1.23457e-07")]
    assert Key("x", "float").encode(-math.inf) == "-inf" and math.isnan(Key("x", "float").decode("nan"))


def test_older_bags_spelling_of_booleans_and_bad_values_are_kept_apart() -> None:
    d = MPC.decode([("stop_requested", "True"), ("switched", "False"), ("iterations", "x"), ("nope", "1")])
    assert d.values == {"stop_requested": True, "switched": False}
    assert d.unparsed == {"iterations": "x"} and d.unknown == {"nope": "1"}
    assert d.get("iterations", -1) == -1


def test_an_undeclared_key_cannot_be_published() -> None:
    with pytest.raises(KeyError, match="undeclared"):
        PLANNER.encode({"mode": "driving", "speed": 1.0})


def test_schemas_are_consistent() -> None:
    for name, schema in SCHEMAS.items():
        assert schema.status_name == name and schema_for_topic(schema.topic) is schema
        for key in schema.keys:
            assert key.description, f"{name}.{key.name} has no description"
            if key.type == "float":
                assert key.unit, f"{name}.{key.name}: a float needs a unit"
    assert {k.name for k in MPC.keys if k.measured} == {"solve_time_ms", "solve_cpu_ms"}
    with pytest.raises(ValueError, match="duplicate"):
        StatusSchema("s", "/s", (Key("a", "int"), Key("a", "int")))
    with pytest.raises(ValueError, match="unknown type"):
        Key("a", "complex")
