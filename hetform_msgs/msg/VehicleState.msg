# The simulator's truth about one vehicle.
uint32 id
string vehicle_type
float64 x                     # [m], world frame
float64 y                     # [m]
float64 theta                 # [rad]
float64 v_x                   # body frame (REP 103: x forward, y left): surge velocity [m/s]
float64 v_y                   # sway velocity [m/s]
float64 omega                 # yaw rate [rad/s]
float64[] actuators           # inputs applied over the last step
float64[3] formation_error    # true q_i - qbar_i (Eq. 5) from true poses; zeros for the leader
