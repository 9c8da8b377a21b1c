"""``/sim/markers``: the world as RViz sees it (vehicles by kind, desired positions, live links).

Three marker namespaces in frame "world", every marker id is the vehicle id (links: one
LINE_LIST with id 0), so each publication replaces the previous one in place:
- ``vehicles``: an oriented shape per kind (vessel ARROW, robot CUBE, PVTOL flat wide CUBE,
  virtual leader SPHERE);
- ``desired``: a small translucent sphere at each follower's desired position
  p_i - e_i = sum_j w_ij (p_j + d_ij(t)) (Eq. 5);
- ``links``: a LINE_LIST segment from source to target of every edge that delivered this step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

FRAME_ID = "world"
VEHICLES_NS = "vehicles"
DESIRED_NS = "desired"
LINKS_NS = "links"

# kind -> (marker type, scale x/y/z [m], colour r/g/b/a)
_SHAPES: dict[str, tuple[int, tuple[float, float, float], tuple[float, float, float, float]]] = {
    "vessel_diagonal": (Marker.ARROW, (0.8, 0.25, 0.25), (0.10, 0.45, 0.90, 1.0)),
    "vessel_coupled": (Marker.ARROW, (0.8, 0.25, 0.25), (0.10, 0.75, 0.85, 1.0)),
    "diff_drive": (Marker.CUBE, (0.45, 0.35, 0.15), (0.95, 0.55, 0.10, 1.0)),
    "pvtol": (Marker.CUBE, (0.15, 0.70, 0.05), (0.60, 0.20, 0.80, 1.0)),
    "virtual": (Marker.SPHERE, (0.35, 0.35, 0.35), (0.90, 0.15, 0.15, 1.0)),
}
_UNKNOWN_SHAPE = (Marker.CYLINDER, (0.3, 0.3, 0.3), (0.5, 0.5, 0.5, 1.0))
_DESIRED_SCALE_M = 0.25
_DESIRED_COLOUR = (0.2, 0.9, 0.2, 0.35)
_LINK_WIDTH_M = 0.04
_LINK_COLOUR = (0.3, 0.3, 0.3, 0.8)


@dataclass(frozen=True)
class VehiclePose:
    """What the markers show of one vehicle: its true pose and (followers) its desired position."""

    id: int
    kind: str
    x: float
    y: float
    theta: float
    desired: tuple[float, float] | None = None


def _colour(rgba: tuple[float, float, float, float]) -> ColorRGBA:
    return ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _marker(ns: str, marker_id: int, marker_type: int, stamp: Time) -> Marker:
    marker = Marker(ns=ns, id=marker_id, type=marker_type, action=Marker.ADD)
    marker.header.frame_id = FRAME_ID
    marker.header.stamp = stamp
    marker.pose.orientation.w = 1.0
    return marker


def vehicle_marker(vehicle: VehiclePose, stamp: Time) -> Marker:
    """The oriented shape of one vehicle, by kind (yaw theta about world z).

    :param vehicle: the vehicle's id, kind and true pose.
    :param stamp: the sample time.
    :returns: a marker in namespace ``vehicles`` with id = vehicle id.
    """
    marker_type, scale, rgba = _SHAPES.get(vehicle.kind, _UNKNOWN_SHAPE)
    marker = _marker(VEHICLES_NS, vehicle.id, marker_type, stamp)
    marker.pose.position.x = float(vehicle.x)
    marker.pose.position.y = float(vehicle.y)
    marker.pose.orientation.z = math.sin(0.5 * vehicle.theta)
    marker.pose.orientation.w = math.cos(0.5 * vehicle.theta)
    marker.scale.x, marker.scale.y, marker.scale.z = scale
    marker.color = _colour(rgba)
    return marker


def desired_marker(vehicle: VehiclePose, stamp: Time) -> Marker:
    """A small translucent sphere at a follower's desired position (Eq. 5).

    :param vehicle: a follower whose ``desired`` is set.
    :param stamp: the sample time.
    :returns: a marker in namespace ``desired`` with id = vehicle id.
    """
    assert vehicle.desired is not None
    marker = _marker(DESIRED_NS, vehicle.id, Marker.SPHERE, stamp)
    marker.pose.position.x = float(vehicle.desired[0])
    marker.pose.position.y = float(vehicle.desired[1])
    marker.scale.x = marker.scale.y = marker.scale.z = _DESIRED_SCALE_M
    marker.color = _colour(_DESIRED_COLOUR)
    return marker


def links_marker(vehicles: Sequence[VehiclePose], links: Sequence[tuple[int, int]], stamp: Time) -> Marker:
    """One LINE_LIST with a segment source -> target per live directed edge.

    :param vehicles: every vehicle (the segment ends are their positions).
    :param links: live edges as (source j, target i).
    :param stamp: the sample time.
    :returns: the marker (action DELETE when no link is live: RViz rejects an empty LINE_LIST).
    """
    marker = _marker(LINKS_NS, 0, Marker.LINE_LIST, stamp)
    by_id = {v.id: v for v in vehicles}
    for source, target in links:
        if source in by_id and target in by_id:
            for end in (by_id[source], by_id[target]):
                marker.points.append(Point(x=float(end.x), y=float(end.y), z=0.0))
    if not marker.points:
        marker.action = Marker.DELETE
    marker.scale.x = _LINK_WIDTH_M
    marker.color = _colour(_LINK_COLOUR)
    return marker


def build_markers(vehicles: Sequence[VehiclePose], links: Sequence[tuple[int, int]], stamp: Time) -> MarkerArray:
    """The whole ``/sim/markers`` message for one sample.

    :param vehicles: every vehicle, leader first.
    :param links: live directed edges (source, target).
    :param stamp: the sample time.
    :returns: vehicles, desired positions of the followers, and the live links.
    """
    markers = [vehicle_marker(v, stamp) for v in vehicles]
    markers += [desired_marker(v, stamp) for v in vehicles if v.desired is not None]
    markers.append(links_marker(vehicles, links, stamp))
    return MarkerArray(markers=markers)
