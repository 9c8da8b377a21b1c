# How a simulator run kept time, published once at its end on /sim/run_stats (latched).
# Wall times are the simulator's own steady clock, so no clock sync between hosts is needed.
std_msgs/Header header        # stamp: the simulated time the run reached
string mode                   # lockstep | realtime
uint32 steps                  # control periods integrated
float64 control_period_s      # h [s]
float64 wall_s                # wall time from step 0 to the last step [s]
float64 real_time_factor      # simulated seconds per wall second over that span
uint32 overruns               # realtime: steps published more than overrun_tolerance_s after start + k h
float64 overrun_tolerance_s   # [s]
float64 max_lag_s             # realtime: largest publication delay behind start + k h [s]
uint32 unsent                 # realtime: steps integrated while catching up, their sample sent to no agent
bool kept_up                  # realtime: RTF >= 0.99 and overruns < 0.5 % of steps (lockstep: true)
# Per agent with a plant, ascending ids. A step's command is on time when the command stamped
# t_k reaches the simulator before step k is integrated, late when it arrives after, missing when
# its sample went out but it never arrives (the world holds the last valid command meanwhile);
# on_time + late + missing = steps - unsent. Latency: wall time from
# the start of publishing the sample of step k to receiving the command stamped t_k [s].
uint32[] ids
uint32[] on_time
uint32[] late
uint32[] missing
float64[] latency_p50_s
float64[] latency_p99_s
float64[] latency_max_s
