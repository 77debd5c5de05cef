# Consecutive measured joint states of the rig, one per rig step, batched: the recorded,
# reliable form of sensor_msgs/JointState. State k holds position[k*n .. (k+1)*n - 1] and
# velocity[k*n .. (k+1)*n - 1], n = the number of names.
std_msgs/Header header            # stamp: time of the first state
uint32 sample_period_ns           # step period (ns)
uint64 first_index                # index of the first state since the rig started
string[] name                     # joint names, the order of each state's values
float32[] position                # joint angles (rad), n per state
float32[] velocity                # joint rates (rad/s), n per state
# float32: angles to ≤ 2.4e-7 rad (|angle| < π), 4000 × finer than a stroke microstep and far
# finer than any joint encoder; half the bytes of float64 on the wire and in the recording.
