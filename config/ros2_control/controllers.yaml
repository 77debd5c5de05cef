# ros2_control controllers of the RoboFly rig (docs/real-rig.md), for controller_manager's
# ros2_control_node with config/ros2_control/robofly.urdf. The names are the defaults of a
# sweep's [ros2_control] section: change both together.
controller_manager:
  ros__parameters:
    # One update per F/T sample: the wrench and the joint states are published at this rate,
    # and the trajectory is sampled at it (the simulated rig steps at its sensor rate, 1 kHz).
    update_rate: 1000
    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController
    force_torque_sensor_broadcaster:
      type: force_torque_sensor_broadcaster/ForceTorqueSensorBroadcaster
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

joint_trajectory_controller:
  ros__parameters:
    joints:
      - left_stroke
      - left_deviation
      - left_rotation
      - right_stroke
      - right_deviation
      - right_rotation
    command_interfaces: [position]
    state_interfaces: [position, velocity]
    # The sweep sends position, rate and acceleration at every point: quintic splines, as
    # robofly's own rig executes them.
    interpolation_method: splines
    allow_partial_joints_goal: false
    open_loop_control: false
    action_monitor_rate: 20.0
    constraints:
      stopped_velocity_tolerance: 0.05   # rad/s
      goal_time: 1.0                     # s after the last point
      # Per joint: trajectory (path) and goal tolerances (rad); 0 = not checked. The
      # servos' deadband is ≈ 3 mrad; the stroke stepper's microstep ≈ 1 mrad.
      left_stroke: {trajectory: 0.1, goal: 0.02}
      left_deviation: {trajectory: 0.1, goal: 0.02}
      left_rotation: {trajectory: 0.2, goal: 0.02}
      right_stroke: {trajectory: 0.1, goal: 0.02}
      right_deviation: {trajectory: 0.1, goal: 0.02}
      right_rotation: {trajectory: 0.2, goal: 0.02}

force_torque_sensor_broadcaster:
  ros__parameters:
    sensor_name: ft_sensor
    frame_id: ft_sensor

joint_state_broadcaster:
  ros__parameters:
    joints:
      - left_stroke
      - left_deviation
      - left_rotation
      - right_stroke
      - right_deviation
      - right_rotation
    interfaces: [position, velocity]
