# One actuator-level setpoint of the rig: stepper positions and servo pulse widths.
builtin_interfaces/Duration time_from_start   # execution time relative to the trajectory stamp
int32[] stepper_index                         # stepper positions (steps from home), per stepper
float64[] servo_pulse_us                      # servo pulse widths (microseconds), per servo
