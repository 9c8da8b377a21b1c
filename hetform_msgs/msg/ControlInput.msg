# What agent id commands.
std_msgs/Header header        # stamp = the sensor stamp this command answers
uint32 id
float64 tau1                  # generic inputs of model (1)
float64 tau2
string[] actuator_names       # e.g. ["F", "T"] or ["tau_L", "tau_R"]
float64[] actuators           # the same command in the vehicle's physical inputs [N, N m]
bool saturated                # an actuator limit clipped this command
