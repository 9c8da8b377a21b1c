# One vehicle's onboard motion sensing (compass + IMU + speed log).
std_msgs/Header header        # stamp = sample time; frame_id = "agent_<id>/base_link"
uint32 id                     # whose motion
float64 heading               # theta [rad], world frame (the displacement-based premise: heading is known)
float64 v_x                   # body frame (REP 103: x forward, y left): surge velocity [m/s]
float64 v_y                   # sway velocity [m/s]
float64 omega                 # yaw rate [rad/s]
float64 dv_x                  # time derivatives of those body components: dv_x/dt [m/s^2]
float64 dv_y                  # dv_y/dt [m/s^2]
float64 domega                # domega/dt [rad/s^2]
uint32[] links_up             # lockstep only, on an agent's own motion: neighbours whose link messages
                              # were delivered in this step (stamps: links_stamps); empty otherwise
builtin_interfaces/Time[] links_stamps  # lockstep only: empty when every links_up entry carries this same
                              # stamp, else the stamp of each entry's messages (older under a delay fault)
