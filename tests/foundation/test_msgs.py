"""Every hetform_msgs type imports and round-trips through rclpy.serialization."""
import math

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from hetform_msgs.msg import (BodyMotion, ControlInput, FormationStatus, GroundTruth, RelativePose,
                              VehicleState)


def _body_motion():
    m = BodyMotion(id=3, heading=-1.25, links_up=[1, 5])
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 12, 340_000_000, "agent_3/base_link"
    m.v_x, m.v_y, m.omega = 1.5, -0.25, 0.75
    m.dv_x, m.dv_y, m.domega = 0.1, 0.2, -0.3
    return m


def _ground_truth():
    truth = GroundTruth()
    truth.header.frame_id = "world"
    for i, kind in enumerate(["virtual", "vessel_diagonal", "diff_drive"]):
        state = VehicleState(id=i, vehicle_type=kind, x=float(i), y=-2.0 * i, theta=0.1 * i,
                             actuators=[0.5 * i, -0.5 * i], formation_error=[0.01, -0.02, 0.003])
        state.v_x = 1.0 + i
        truth.vehicles.append(state)
    return truth


CASES = [
    _body_motion(),
    RelativePose(observer_id=6, target_id=1, dx=-3.5, dy=2.25, dtheta=math.pi),
    ControlInput(id=7, tau1=1.5, tau2=-2.5, actuator_names=["tau_L", "tau_R"], actuators=[0.1, -0.2],
                 saturated=True),
    FormationStatus(id=9, formation_error=[0.1, 0.2, 0.3], z=[1.0, 2.0, 3.0], s=-0.5,
                    mode=FormationStatus.DEGRADED, neighbors_used=[3], weights_used=[1.0], rejected_messages=2),
    VehicleState(id=2, vehicle_type="pvtol", x=1.0, y=2.0, theta=3.0, actuators=[9.81, 0.0]),
    _ground_truth(),
]


@pytest.mark.parametrize("message", CASES, ids=lambda m: type(m).__name__)
def test_round_trip_through_cdr(message):
    data = serialize_message(message)
    assert isinstance(data, bytes) and len(data) > 4
    assert deserialize_message(data, type(message)) == message


def test_formation_status_mode_constants():
    assert (FormationStatus.NOMINAL, FormationStatus.HYBRID, FormationStatus.DEGRADED,
            FormationStatus.HOLD) == (0, 1, 2, 3)
