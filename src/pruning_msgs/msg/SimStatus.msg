# The simulator's clock and lockstep bookkeeping, once per published frame.
std_msgs/Header header       # stamp = the frame's stamp t_k
uint64 frame                 # k
string mode                  # lockstep | realtime
uint32 missed_commands       # frames advanced without the command answering them (bounded wait ran out)
uint32 seed                  # world seed of the current reset
