"""Runtime access to ROS interface definitions: message classes, .msg text and type hashes.

MCAP schemas in the rosbag2 layout carry the full ``ros2msg`` definition text (dependencies
appended, as rosbag2 writes them) and the RIHS01 type hash that rosidl generated.
"""
from __future__ import annotations

import importlib
import json
import os
import re
import sys
from functools import lru_cache

os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory  # noqa: E402

# rosbag2's own regex for the field types of a .msg text.
_FIELD = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"})


class InterfaceError(LookupError):
    """A message type that is not installed or not well formed."""


def normalise_type(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'."""
    parts = type_name.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and parts[1] == "msg":
        return type_name
    raise InterfaceError(f"not a message type name: '{type_name}'")


def _msg_file(type_name: str) -> str:
    package, _, name = normalise_type(type_name).split("/")
    try:
        share = get_package_share_directory(package)
    except PackageNotFoundError as exc:
        raise InterfaceError(f"interface package '{package}' is not installed") from exc
    path = os.path.join(share, "msg", name + ".msg")
    if not os.path.isfile(path):
        raise InterfaceError(f"no definition for '{type_name}' ({path} missing)")
    return path


@lru_cache(maxsize=None)
def msg_definition(type_name: str) -> str:
    """Full definition text of a message type, its dependencies appended depth first, as rosbag2 writes it."""
    seen: set[str] = set()

    def expand(name: str) -> str:
        package = normalise_type(name).split("/")[0]
        with open(_msg_file(name), encoding="utf-8") as handle:
            text = handle.read()
        out = text
        deps = {t if "/" in t else f"{package}/{t}" for t in _FIELD.findall(text) if t not in _PRIMITIVES}
        for dep in sorted(deps):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + "=" * 80 + "\nMSG: " + dep + "\n" + expand(dep)
        return out

    return expand(type_name)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """RIHS01 type hash of a message type, from the JSON type description rosidl installed."""
    full = normalise_type(type_name)
    with open(_msg_file(full)[:-4] + ".json", encoding="utf-8") as handle:
        description = json.load(handle)
    for entry in description["type_hashes"]:
        if entry["type_name"] == full:
            return entry["hash_string"]
    raise InterfaceError(f"no type hash for '{type_name}'")


def message_class(type_name: str) -> type:
    """The Python class of a message type, e.g. ``message_class('hetform_msgs/msg/GroundTruth')``."""
    package, _, name = normalise_type(type_name).split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as exc:
        raise InterfaceError(f"message type '{type_name}' is not importable") from exc


def type_name_of(message_type: type) -> str:
    """'pkg/msg/Type' of a message class."""
    package = message_type.__module__.split(".")[0]
    return f"{package}/msg/{message_type.__name__}"
