"""/sim/markers: shapes by kind, orientation, desired positions and live links."""
from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Time
from visualization_msgs.msg import Marker

from hetform_sim.markers import VehiclePose, build_markers, links_marker

STAMP = Time(sec=3, nanosec=250_000_000)
VEHICLES = [VehiclePose(0, "virtual", 0.0, 0.0, 0.0),
            VehiclePose(1, "vessel_diagonal", 1.0, 2.0, math.pi / 2, (1.5, 2.5)),
            VehiclePose(2, "diff_drive", -1.0, 0.0, math.pi, (-1.0, 0.5)),
            VehiclePose(3, "pvtol", 0.0, -3.0, -math.pi / 2, (0.0, -2.0))]


def _by_ns(markers):
    out = {}
    for marker in markers.markers:
        out.setdefault(marker.ns, []).append(marker)
    return out


def test_vehicles_are_oriented_shapes_by_kind():
    vehicles = _by_ns(build_markers(VEHICLES, [(0, 1)], STAMP))["vehicles"]
    assert [(m.id, m.type) for m in vehicles] == [(0, Marker.SPHERE), (1, Marker.ARROW), (2, Marker.CUBE),
                                                  (3, Marker.CUBE)]
    pvtol, robot = vehicles[3], vehicles[2]
    assert pvtol.scale.y > 3 * pvtol.scale.x and pvtol.scale.z < robot.scale.z  # flat and wide
    vessel = vehicles[1]
    assert (vessel.pose.position.x, vessel.pose.position.y) == (1.0, 2.0)
    # Yaw pi/2 about z: q = (0, 0, sin(pi/4), cos(pi/4)).
    assert (vessel.pose.orientation.z, vessel.pose.orientation.w) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))
    assert all(m.header.frame_id == "world" and m.header.stamp == STAMP for m in vehicles)


def test_desired_positions_are_small_translucent_spheres_of_the_followers():
    desired = _by_ns(build_markers(VEHICLES, [], STAMP))["desired"]
    assert [m.id for m in desired] == [1, 2, 3]
    assert [(m.pose.position.x, m.pose.position.y) for m in desired] == [(1.5, 2.5), (-1.0, 0.5), (0.0, -2.0)]
    assert all(m.type == Marker.SPHERE and 0.0 < m.color.a < 1.0 and m.scale.x < 0.5 for m in desired)


def test_live_links_are_one_line_list_from_source_to_target():
    links = _by_ns(build_markers(VEHICLES, [(0, 1), (1, 2)], STAMP))["links"]
    assert len(links) == 1 and links[0].type == Marker.LINE_LIST and links[0].action == Marker.ADD
    assert [(p.x, p.y) for p in links[0].points] == [(0.0, 0.0), (1.0, 2.0), (1.0, 2.0), (-1.0, 0.0)]


def test_no_live_link_deletes_the_line_list():
    assert links_marker(VEHICLES, [], STAMP).action == Marker.DELETE
