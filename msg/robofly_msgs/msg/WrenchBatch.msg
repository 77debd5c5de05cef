# Consecutive force/torque samples of the rig's 6-axis F/T sensor, batched for high rates.
# Forces in N, torques in N m, both in the sensor frame (header.frame_id).
std_msgs/Header header            # stamp: time of the first sample; frame_id: sensor frame
uint32 sample_period_ns           # sample period (ns)
uint64 first_index                # index of the first sample since the rig started
geometry_msgs/Vector3[] force     # force (N), one per sample
geometry_msgs/Vector3[] torque    # torque (N m), one per sample
uint8[] flags                     # per sample: 1 sensor saturated/over range, 2 actuator at a
                                  # limit, 4 sample held (no new transducer sample); empty = 0
