# Every vehicle's true state, for recording and plots only (no agent subscribes to it).
std_msgs/Header header
VehicleState[] vehicles       # every vehicle, the leader first; a virtual leader has vehicle_type "virtual"
