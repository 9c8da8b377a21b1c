# A change in an agent's liveness or actuator watchdog, as the simulator saw it (docs/faults.md).
# Published on /sim/agent_events (recorded); the launcher sends EXITED on /hetform/launcher/node_exits.
uint8 DIED=0                  # its node stopped answering or left the graph: its broadcast is silenced
uint8 REJOINED=1              # it answers again: its broadcast is relayed again
uint8 COMMAND_TIMEOUT=2       # its command is older than command_timeout_s: on_command_timeout applies
uint8 COMMAND_RESUMED=3       # a valid command reached its plant again
uint8 EXITED=4                # (launcher) its process ended; reason says how
std_msgs/Header header        # stamp: the simulated time of the change
uint32 id                     # the agent
uint8 event
string reason                 # one line, e.g. "its cmd publisher left the graph", "killed by SIGKILL"
