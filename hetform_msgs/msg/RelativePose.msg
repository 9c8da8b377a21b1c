# Agent observer_id's measurement of neighbour target_id.
std_msgs/Header header
uint32 observer_id
uint32 target_id
float64 dx                    # p_j - p_i expressed in the observer's body frame [m]
float64 dy                    # [m]
float64 dtheta                # theta_j - theta_i [rad], wrapped to (-pi, pi]
