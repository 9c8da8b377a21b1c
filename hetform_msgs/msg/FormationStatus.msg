# Agent id's own view of the formation (no global information).
uint8 NOMINAL=0
uint8 HYBRID=1                # Remark 3 switch of the paper's law is active
uint8 DEGRADED=2              # a link is lost, weights renormalised
uint8 HOLD=3                  # no neighbour: safe stop
std_msgs/Header header
uint32 id
float64[3] formation_error    # q_i - qbar_i from relative measurements: x [m], y [m], theta [rad] (Eq. 5)
float64[3] z                  # Eq. (8)
float64 s                     # Eq. (22)
uint8 mode
uint32[] neighbors_used
float64[] weights_used
uint32 rejected_messages      # stale, out-of-order or non-finite inputs rejected so far
float64[] neighbors_age_s     # per neighbors_used: t_k minus the stamp of the sample used [s] (> 0 under
                              # a delay fault or while a silent link is held)
