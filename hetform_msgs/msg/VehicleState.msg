# The simulator's truth about one vehicle.
uint32 id
string vehicle_type
float64 x                     # [m], world frame
float64 y                     # [m]
float64 theta                 # [rad]
geometry_msgs/Twist velocity  # body frame
float64[] actuators           # inputs applied over the last step
float64[3] formation_error    # true q_i - qbar_i (Eq. 5) from true poses; zeros for the leader
