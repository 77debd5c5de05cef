# Consecutive force/torque samples of the rig's 6-axis F/T sensor, batched for high rates.
# Forces in N, torques in N m, both in the sensor frame (header.frame_id).
#
# Two forms. Either force/torque hold the samples, or (a transducer read through an ADC, such
# as the simulated one) force and torque are empty and sample k is
#   C · (gauge_code[6k .. 6k+6] · gauge_lsb_v − gauge_tare_v)
# with C = calibration (6 × 6, row-major, rows Fx Fy Fz Tx Ty Tz in N/V and N m/V): the
# converter's own codes, from which the rig computed its samples — bit for bit the same
# wrench, in a fifth of the bytes. A rig sends this form only for a batch whose every sample
# it reproduces exactly.
std_msgs/Header header            # stamp: time of the first sample; frame_id: sensor frame
uint32 sample_period_ns           # sample period (ns)
uint64 first_index                # index of the first sample since the rig started
geometry_msgs/Vector3[] force     # force (N), one per sample (empty in the gauge form)
geometry_msgs/Vector3[] torque    # torque (N m), one per sample (empty in the gauge form)
uint8[] flags                     # per sample: 1 sensor saturated/over range, 2 actuator at a
                                  # limit, 4 sample held (no new transducer sample); empty = 0
int32[] gauge_code                # gauge form: six ADC codes per sample; empty otherwise
float64 gauge_lsb_v               # gauge form: volts of one code
float64[] gauge_tare_v            # gauge form: the tare in force (six gauge volts)
float64[] calibration             # gauge form: C, 36 values row-major
