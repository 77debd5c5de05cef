# A chunk of time-stamped actuator setpoints, computed from joint setpoints through the
# rig's motor map and servo calibration tables.
std_msgs/Header header               # stamp: rig time of time_from_start = 0
string[] stepper_names               # stepper axes, in stepper_index order
string[] servo_names                 # servo axes, in servo_pulse_us order
robofly_msgs/ActuatorPoint[] points  # setpoints, time_from_start strictly increasing
