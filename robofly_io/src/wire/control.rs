//! The ros2_control side of the wire: `control_msgs/action/FollowJointTrajectory` (goal,
//! result, feedback), its tolerances, `control_msgs/msg/JointTrajectoryControllerState` and the
//! multi-DOF trajectory types they embed, laid out field for field as in ROS 2 Jazzy
//! (control_msgs 5, trajectory_msgs, geometry_msgs), so that a stock
//! `joint_trajectory_controller` and `ros2 action send_goal` interoperate with them.
//!
//! The action's parts are plain serde structs for ros2-client's action machinery
//! (`ros2_client::action`), which wraps them in the generated `FollowJointTrajectory_SendGoal_Request`
//! (goal id and goal), `…_GetResult_Response` (status and result) and `…_FeedbackMessage`
//! (goal id and feedback), named `control_msgs::action::dds_::FollowJointTrajectory_…_` on the
//! wire.

use super::msgs::{Duration, Header, JointTrajectory, JointTrajectoryPoint, Transform, Vector3};
use serde::{Deserialize, Serialize};

/// ROS package of the action and the controller state.
pub const CONTROL_MSGS: &str = "control_msgs";
/// Name of the action type inside [`CONTROL_MSGS`].
pub const FOLLOW_JOINT_TRAJECTORY: &str = "FollowJointTrajectory";
/// Full name of the action type.
pub const FOLLOW_JOINT_TRAJECTORY_TYPE: &str = "control_msgs/action/FollowJointTrajectory";
/// Full name of the controller state type.
pub const CONTROLLER_STATE_TYPE: &str = "control_msgs/msg/JointTrajectoryControllerState";

/// `geometry_msgs/msg/Twist`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear rate.
    pub linear: Vector3,
    /// Angular rate.
    pub angular: Vector3,
}

/// `trajectory_msgs/msg/MultiDOFJointTrajectoryPoint` (unused by the rig: always empty).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDofJointTrajectoryPoint {
    /// Poses.
    pub transforms: Vec<Transform>,
    /// Rates.
    pub velocities: Vec<Twist>,
    /// Accelerations.
    pub accelerations: Vec<Twist>,
    /// Time relative to the trajectory's stamp.
    pub time_from_start: Duration,
}

/// `trajectory_msgs/msg/MultiDOFJointTrajectory` (unused by the rig: always empty).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDofJointTrajectory {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Points.
    pub points: Vec<MultiDofJointTrajectoryPoint>,
}

/// `control_msgs/msg/JointTolerance`: 0 = the controller's default, −1 = no limit.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTolerance {
    /// Joint name.
    pub name: String,
    /// Position tolerance (rad).
    pub position: f64,
    /// Velocity tolerance (rad/s).
    pub velocity: f64,
    /// Acceleration tolerance (rad/s²).
    pub acceleration: f64,
}

/// `control_msgs/msg/JointComponentTolerance` (multi-DOF joints; the rig has none).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointComponentTolerance {
    /// Joint name.
    pub joint_name: String,
    /// `X_AXIS = 1` … `ROTATION = 5`.
    pub component: u16,
    /// Position tolerance.
    pub position: f64,
    /// Velocity tolerance.
    pub velocity: f64,
    /// Acceleration tolerance.
    pub acceleration: f64,
}

/// `control_msgs/action/FollowJointTrajectory` goal.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryGoal {
    /// The trajectory; `header.stamp` zero = start on receipt.
    pub trajectory: JointTrajectory,
    /// Multi-DOF part (empty).
    pub multi_dof_trajectory: MultiDofJointTrajectory,
    /// Limits on |desired − actual| while the trajectory runs.
    pub path_tolerance: Vec<JointTolerance>,
    /// Multi-DOF path tolerances (empty).
    pub component_path_tolerance: Vec<JointComponentTolerance>,
    /// Limits on |last point − actual| at the end.
    pub goal_tolerance: Vec<JointTolerance>,
    /// Multi-DOF goal tolerances (empty).
    pub component_goal_tolerance: Vec<JointComponentTolerance>,
    /// How long after the last point the goal tolerance may still be reached.
    pub goal_time_tolerance: Duration,
}
impl ros2_client::Message for FollowJointTrajectoryGoal {}

/// `control_msgs/action/FollowJointTrajectory` result.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryResult {
    /// One of the `error_code` constants ([`FollowJointTrajectoryResult::SUCCESSFUL`], …).
    pub error_code: i32,
    /// What went wrong, by joint and tolerance.
    pub error_string: String,
}
impl ros2_client::Message for FollowJointTrajectoryResult {}

impl FollowJointTrajectoryResult {
    /// The trajectory ran within its tolerances.
    pub const SUCCESSFUL: i32 = 0;
    /// The goal is malformed (no points, times not increasing, sizes wrong).
    pub const INVALID_GOAL: i32 = -1;
    /// The joint names are not the controller's.
    pub const INVALID_JOINTS: i32 = -2;
    /// The trajectory ended before it arrived.
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    /// |desired − actual| exceeded a path tolerance.
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    /// The joints were not within the goal tolerance in time.
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;
}

/// `control_msgs/action/FollowJointTrajectory` feedback.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryFeedback {
    /// Time of the state.
    pub header: Header,
    /// Joint names, in the order of the points' vectors.
    pub joint_names: Vec<String>,
    /// Where the joints should be.
    pub desired: JointTrajectoryPoint,
    /// Where they are.
    pub actual: JointTrajectoryPoint,
    /// desired − actual.
    pub error: JointTrajectoryPoint,
    /// Multi-DOF joints (empty).
    pub multi_dof_joint_names: Vec<String>,
    /// Multi-DOF desired (empty).
    pub multi_dof_desired: MultiDofJointTrajectoryPoint,
    /// Multi-DOF actual (empty).
    pub multi_dof_actual: MultiDofJointTrajectoryPoint,
    /// Multi-DOF error (empty).
    pub multi_dof_error: MultiDofJointTrajectoryPoint,
}
impl ros2_client::Message for FollowJointTrajectoryFeedback {}

/// `control_msgs/msg/JointTrajectoryControllerState` (Jazzy: with the deprecated `desired`
/// and `actual`, filled like `reference` and `feedback`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryControllerState {
    /// Time of the controller update.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// The setpoint.
    pub reference: JointTrajectoryPoint,
    /// The measured state.
    pub feedback: JointTrajectoryPoint,
    /// reference − feedback.
    pub error: JointTrajectoryPoint,
    /// What the controller commands the hardware (position interface: the reference).
    pub output: JointTrajectoryPoint,
    /// Deprecated copy of `reference`.
    pub desired: JointTrajectoryPoint,
    /// Deprecated copy of `feedback`.
    pub actual: JointTrajectoryPoint,
    /// Multi-DOF joints (empty).
    pub multi_dof_joint_names: Vec<String>,
    /// Multi-DOF reference (empty).
    pub multi_dof_reference: MultiDofJointTrajectoryPoint,
    /// Multi-DOF feedback (empty).
    pub multi_dof_feedback: MultiDofJointTrajectoryPoint,
    /// Multi-DOF error (empty).
    pub multi_dof_error: MultiDofJointTrajectoryPoint,
    /// Multi-DOF output (empty).
    pub multi_dof_output: MultiDofJointTrajectoryPoint,
    /// Multi-DOF desired (empty).
    pub multi_dof_desired: MultiDofJointTrajectoryPoint,
    /// Multi-DOF actual (empty).
    pub multi_dof_actual: MultiDofJointTrajectoryPoint,
}
impl ros2_client::Message for JointTrajectoryControllerState {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::Time;
    use byteorder::LittleEndian;

    #[test]
    fn a_goal_encodes_in_msg_order_with_empty_multi_dof_parts() {
        // A one-joint, one-point goal, encoded by hand as plain CDR: every array a u32 count,
        // strings NUL-terminated with their length, 8-byte alignment relative to the body.
        let goal = FollowJointTrajectoryGoal {
            trajectory: JointTrajectory {
                header: Header {
                    stamp: Time { sec: 2, nanosec: 3 },
                    frame_id: String::new(),
                },
                joint_names: vec!["a".into()],
                points: vec![JointTrajectoryPoint {
                    positions: vec![0.5],
                    time_from_start: Duration { sec: 1, nanosec: 0 },
                    ..Default::default()
                }],
            },
            goal_time_tolerance: Duration { sec: 0, nanosec: 7 },
            ..Default::default()
        };
        let body = cdr_encoding::to_vec::<_, LittleEndian>(&goal).unwrap();
        let mut want: Vec<u8> = Vec::new();
        let u32s = |w: &mut Vec<u8>, v: &[u32]| v.iter().for_each(|x| w.extend(x.to_le_bytes()));
        u32s(&mut want, &[2, 3, 1]); // stamp, frame_id ""
        want.push(0);
        want.extend([0u8; 3]); // pad to 4
        u32s(&mut want, &[1, 2]); // one name "a"
        want.extend(b"a\0");
        want.extend([0u8; 2]);
        u32s(&mut want, &[1, 1]); // one point, one position
        want.extend([0u8; 4]); // pad to 8
        want.extend(0.5f64.to_le_bytes());
        u32s(&mut want, &[0, 0, 0, 1, 0]); // no vel/acc/effort; time_from_start
        // multi_dof_trajectory: empty header (stamp, frame ""), no names, no points.
        u32s(&mut want, &[0, 0, 1]);
        want.push(0);
        want.extend([0u8; 3]);
        u32s(&mut want, &[0, 0]);
        u32s(&mut want, &[0, 0, 0, 0]); // four empty tolerance arrays
        u32s(&mut want, &[0, 7]); // goal_time_tolerance
        assert_eq!(body, want);
        let (back, _) =
            cdr_encoding::from_bytes::<FollowJointTrajectoryGoal, LittleEndian>(&body).unwrap();
        assert_eq!(back, goal);
    }

    #[test]
    fn the_result_is_a_code_and_a_string() {
        let r = FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::PATH_TOLERANCE_VIOLATED,
            error_string: "x".into(),
        };
        let body = cdr_encoding::to_vec::<_, LittleEndian>(&r).unwrap();
        let mut want = (-4i32).to_le_bytes().to_vec();
        want.extend(2u32.to_le_bytes());
        want.extend(b"x\0");
        assert_eq!(body, want);
    }
}
