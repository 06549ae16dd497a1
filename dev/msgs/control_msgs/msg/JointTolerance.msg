# How far a joint may be from its setpoint. 0: the default (here: not checked); -1: no limit.
string name
float64 position
float64 velocity
float64 acceleration
