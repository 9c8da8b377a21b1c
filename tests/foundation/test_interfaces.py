"""The .msg definition text and type hash of each type can be found at runtime (MCAP schemas)."""
import re

import pytest

from hetform_bringup.interfaces import InterfaceError, message_class, msg_definition, type_hash, type_name_of

TYPES = ["BodyMotion", "RelativePose", "ControlInput", "FormationStatus", "VehicleState", "GroundTruth"]


@pytest.mark.parametrize("name", TYPES)
def test_definition_text_and_hash(name):
    full = f"hetform_msgs/msg/{name}"
    text = msg_definition(full)
    assert text.splitlines()[0].startswith("#") or " " in text.splitlines()[0]
    assert re.fullmatch(r"RIHS01_[0-9a-f]{64}", type_hash(full))
    cls = message_class(full)
    assert cls.__name__ == name and type_name_of(cls) == full


def test_dependencies_are_appended_as_rosbag2_does():
    text = msg_definition("hetform_msgs/GroundTruth")
    sections = re.findall(r"^MSG: (\S+)$", text, flags=re.M)
    assert "hetform_msgs/VehicleState" in sections
    assert "std_msgs/Header" in sections and not any(s.startswith("geometry_msgs/") for s in sections)
    assert "builtin_interfaces/Time" in sections
    assert len(sections) == len(set(sections))


def test_unknown_types_are_clear_errors():
    with pytest.raises(InterfaceError, match="not installed"):
        msg_definition("no_such_pkg/msg/Thing")
    with pytest.raises(InterfaceError, match="not a message type"):
        message_class("GroundTruth")
