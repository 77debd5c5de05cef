//! The interfaces of a standard ros2_control rig over ROS 2: their names ([`ControlNames`],
//! defaults as ros2_controllers name them), the `control_msgs/action/FollowJointTrajectory`
//! action of a `joint_trajectory_controller` ([`FjtServer`], [`FjtClient`], on
//! ros2-client's action machinery) and the controller's state publisher
//! ([`StatePublisher`]). The wrench, joint states and the `~/joint_trajectory` topic are
//! plain topics of the [`Transport`](super::Transport) trait.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use byteorder::LittleEndian;
use ros2_client::action::{
    ActionClient, ActionClientQosPolicies, ActionServer, ActionServerQosPolicies,
    GetResultResponse, SendGoalResponse,
};
use ros2_client::action_msgs::{
    CancelGoalResponse, CancelGoalResponseEnum, GoalInfo, GoalStatus, GoalStatusArray,
};
use ros2_client::dds::rustdds::DomainParticipant;
use ros2_client::{ActionTypeName, MessageTypeName, Node, ServiceMapping};
use serde::{Deserialize, Serialize};

pub use ros2_client::RmwRequestId;
pub use ros2_client::action::{GoalId, GoalStatusEnum};

use super::ros2::{Ros2Transport, create_err, lock, qos_profile, split_name};
use super::{Qos, TransportError, check_name};
use crate::wire::{
    CONTROL_MSGS, FOLLOW_JOINT_TRAJECTORY, FollowJointTrajectoryFeedback,
    FollowJointTrajectoryGoal, FollowJointTrajectoryResult, JointTrajectoryControllerState, Time,
};

/// The names of a ros2_control rig's interfaces (sweep section `[ros2_control]`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlNames {
    /// Namespace of the controller manager (`""`: the root, as a stock bringup).
    pub namespace: String,
    /// Name of the `joint_trajectory_controller`.
    pub trajectory_controller: String,
    /// Name of the `force_torque_sensor_broadcaster`.
    pub ft_broadcaster: String,
    /// Joint states of the `joint_state_broadcaster`, relative to the namespace.
    pub joint_states: String,
    /// A `std_srvs/srv/Trigger` service that zeroes the F/T sensor (absolute name); empty:
    /// the sweep measures the zero at rest in the park pose itself.
    pub tare_service: String,
}

impl Default for ControlNames {
    fn default() -> Self {
        ControlNames {
            namespace: String::new(),
            trajectory_controller: "joint_trajectory_controller".into(),
            ft_broadcaster: "force_torque_sensor_broadcaster".into(),
            joint_states: "joint_states".into(),
            tare_service: String::new(),
        }
    }
}

impl ControlNames {
    fn under(&self, rel: &str) -> String {
        format!("{}/{rel}", self.namespace.trim_end_matches('/'))
    }
    /// `<ns>/<controller>/follow_joint_trajectory`.
    pub fn action(&self) -> String {
        self.under(&format!(
            "{}/follow_joint_trajectory",
            self.trajectory_controller
        ))
    }
    /// `<ns>/<controller>/joint_trajectory` (the topic form of a goal).
    pub fn joint_trajectory(&self) -> String {
        self.under(&format!("{}/joint_trajectory", self.trajectory_controller))
    }
    /// `<ns>/<controller>/controller_state`.
    pub fn controller_state(&self) -> String {
        self.under(&format!("{}/controller_state", self.trajectory_controller))
    }
    /// `<ns>/<broadcaster>/wrench`.
    pub fn wrench(&self) -> String {
        self.under(&format!("{}/wrench", self.ft_broadcaster))
    }
    /// `<ns>/joint_states`.
    pub fn joint_states(&self) -> String {
        self.under(&self.joint_states)
    }
    /// Every name valid, or the first bad one named.
    pub fn check(&self) -> Result<(), TransportError> {
        for n in [
            self.action(),
            self.controller_state(),
            self.wrench(),
            self.joint_states(),
        ] {
            check_name(&n)?;
        }
        if !self.tare_service.is_empty() {
            check_name(&self.tare_service)?;
        }
        Ok(())
    }
}

/// QoS of the wrench and joint states: Reliable, as ros2_controllers' broadcasters publish
/// (`SystemDefaultsQoS`); the rig keeps 100 samples, the sweep's reader 10 000.
pub const fn state_qos() -> Qos {
    Qos::reliable(100)
}

/// The 16 bytes of a goal id.
pub fn goal_key(id: &GoalId) -> [u8; 16] {
    let b = cdr_encoding::to_vec::<_, LittleEndian>(id).unwrap_or_default();
    std::array::from_fn(|i| b.get(i).copied().unwrap_or(0))
}

fn ros_time(t: Time) -> ros2_client::builtin_interfaces::Time {
    ros2_client::builtin_interfaces::Time::from_nanos(t.as_nanos())
}

fn our_time(t: ros2_client::builtin_interfaces::Time) -> Time {
    Time::from_nanos(t.to_nanos())
}

/// The action's services: the defaults of rcl_action (Reliable, Volatile, KeepLast(10));
/// the status topic Reliable, TransientLocal, KeepLast(1).
fn service_qos() -> ros2_client::QosProfile {
    qos_profile(Qos::reliable(10))
}
fn status_qos() -> ros2_client::QosProfile {
    qos_profile(Qos::latched(1))
}

fn action_type() -> ActionTypeName {
    ActionTypeName::new(CONTROL_MSGS, FOLLOW_JOINT_TRAJECTORY)
}

type Server = ActionServer<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;
type Client = ActionClient<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;

/// The cancel request's layout, to read its goal id (ros2-client keeps the field private).
#[derive(Deserialize)]
struct CancelRequestView {
    goal_id: [u8; 16],
    stamp: Time,
}

/// A goal that arrived at the server.
#[derive(Debug, Clone)]
pub struct GoalRequest {
    /// Request id, for [`FjtServer::answer_goal`].
    pub request: RmwRequestId,
    /// The goal's id.
    pub id: GoalId,
    /// The goal.
    pub goal: FollowJointTrajectoryGoal,
}

/// The server side of `FollowJointTrajectory`, polled by the rig's loop.
pub struct FjtServer {
    name: String,
    server: Server,
    _node: Arc<Mutex<Node>>,
}

impl FjtServer {
    fn err(&self, what: &str, e: impl std::fmt::Debug) -> TransportError {
        TransportError::Receive {
            transport: "ros2",
            topic: format!("{} ({what})", self.name),
            detail: format!("{e:?}"),
        }
    }
    fn send_err(&self, what: &str, e: impl std::fmt::Debug) -> TransportError {
        TransportError::Send {
            transport: "ros2",
            topic: format!("{} ({what})", self.name),
            detail: format!("{e:?}"),
        }
    }

    /// The next goal request, if any.
    pub fn try_goal(&mut self) -> Result<Option<GoalRequest>, TransportError> {
        match self.server.receive_goal() {
            Ok(Some((request, r))) => Ok(Some(GoalRequest {
                request,
                id: r.goal_id,
                goal: r.goal,
            })),
            Ok(None) => Ok(None),
            Err(e) => Err(self.err("send_goal", e)),
        }
    }

    /// Accept or reject a goal; `stamp` is the server's time of the answer.
    pub fn answer_goal(
        &mut self,
        request: RmwRequestId,
        accepted: bool,
        stamp: Time,
    ) -> Result<(), TransportError> {
        self.server
            .send_goal_response(
                request,
                SendGoalResponse {
                    accepted,
                    stamp: ros_time(stamp),
                },
            )
            .map_err(|e| self.send_err("send_goal", e))
    }

    /// The next cancel request: its request id, the goal id's bytes (all zero: every goal)
    /// and its stamp (cancel goals accepted at or before it; zero: none by time).
    pub fn try_cancel(&mut self) -> Result<Option<(RmwRequestId, [u8; 16], Time)>, TransportError> {
        match self.server.receive_cancel_request() {
            Ok(Some((request, r))) => {
                let bytes = cdr_encoding::to_vec::<_, LittleEndian>(&r)
                    .map_err(|e| self.err("cancel_goal", e))?;
                let (v, _) = cdr_encoding::from_bytes::<CancelRequestView, LittleEndian>(&bytes)
                    .map_err(|e| self.err("cancel_goal", e))?;
                Ok(Some((request, v.goal_id, v.stamp)))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(self.err("cancel_goal", e)),
        }
    }

    /// Answer a cancel request with the goals now canceling (none: `UNKNOWN_GOAL` if
    /// `known` is false, else `GOAL_TERMINATED`).
    pub fn answer_cancel(
        &mut self,
        request: RmwRequestId,
        canceling: &[(GoalId, Time)],
        known: bool,
    ) -> Result<(), TransportError> {
        let return_code = if !canceling.is_empty() {
            CancelGoalResponseEnum::None
        } else if known {
            CancelGoalResponseEnum::GoalTerminated
        } else {
            CancelGoalResponseEnum::UnknownGoal
        };
        let goals_canceling = canceling
            .iter()
            .map(|(id, t)| GoalInfo {
                goal_id: *id,
                stamp: ros_time(*t),
            })
            .collect();
        self.server
            .send_cancel_response(
                request,
                CancelGoalResponse {
                    return_code,
                    goals_canceling,
                },
            )
            .map_err(|e| self.send_err("cancel_goal", e))
    }

    /// The next result request (its request id and goal id), if any.
    pub fn try_result_request(&mut self) -> Result<Option<(RmwRequestId, GoalId)>, TransportError> {
        match self.server.receive_result_request() {
            Ok(Some((request, r))) => Ok(Some((request, r.goal_id))),
            Ok(None) => Ok(None),
            Err(e) => Err(self.err("get_result", e)),
        }
    }

    /// Answer a result request.
    pub fn send_result(
        &mut self,
        request: RmwRequestId,
        status: GoalStatusEnum,
        result: FollowJointTrajectoryResult,
    ) -> Result<(), TransportError> {
        self.server
            .send_result(request, GetResultResponse { status, result })
            .map_err(|e| self.send_err("get_result", e))
    }

    /// Publish feedback of goal `id`.
    pub fn feedback(
        &mut self,
        id: GoalId,
        fb: FollowJointTrajectoryFeedback,
    ) -> Result<(), TransportError> {
        self.server
            .send_feedback(id, fb)
            .map_err(|e| self.send_err("feedback", e))
    }

    /// Publish the status of every known goal: (id, accept time, status).
    pub fn statuses(
        &mut self,
        goals: &[(GoalId, Time, GoalStatusEnum)],
    ) -> Result<(), TransportError> {
        let status_list = goals
            .iter()
            .map(|(id, t, s)| GoalStatus {
                goal_info: GoalInfo {
                    goal_id: *id,
                    stamp: ros_time(*t),
                },
                status: *s,
            })
            .collect();
        self.server
            .send_goal_statuses(GoalStatusArray { status_list })
            .map_err(|e| self.send_err("status", e))
    }
}

/// A goal the client sent, with the times of its round trip.
#[derive(Debug, Clone)]
pub struct SentGoal {
    /// The goal's id.
    pub id: GoalId,
    /// Whether the server accepted it.
    pub accepted: bool,
    /// The server's time of its answer.
    pub stamp: Time,
    /// Client clock (UNIX ns) just before sending.
    pub sent_ns: i64,
    /// Client clock (UNIX ns) when the answer arrived.
    pub answered_ns: i64,
}

/// The client side of `FollowJointTrajectory`.
pub struct FjtClient {
    name: String,
    client: Client,
    dp: DomainParticipant,
    _node: Arc<Mutex<Node>>,
}

/// The client's clock: UNIX time (ns).
pub fn unix_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

impl FjtClient {
    fn err(&self, what: &str, e: impl std::fmt::Debug) -> TransportError {
        TransportError::Send {
            transport: "ros2",
            topic: format!("{} ({what})", self.name),
            detail: format!("{e:?}"),
        }
    }

    /// Whether the server's goal, result and cancel services are discovered, waiting up to
    /// `timeout`.
    pub fn wait_ready(&self, timeout: Duration) -> bool {
        let want: Vec<String> = ["send_goal", "get_result", "cancel_goal"]
            .iter()
            .map(|s| format!("rq{}/_action/{s}Request", self.name))
            .collect();
        let deadline = Instant::now() + timeout;
        loop {
            let readers = self.dp.discovered_readers();
            if want.iter().all(|w| {
                readers
                    .iter()
                    .any(|r| &r.subscription_topic_data.topic_name == w)
            }) {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Send `goal` and wait up to `timeout` for the server's answer.
    pub fn send_goal(
        &mut self,
        goal: FollowJointTrajectoryGoal,
        timeout: Duration,
    ) -> Result<SentGoal, TransportError> {
        let sent_ns = unix_ns();
        let (req, id) = self
            .client
            .send_goal(goal)
            .map_err(|e| self.err("send_goal", e))?;
        let deadline = Instant::now() + timeout;
        loop {
            match self.client.receive_goal_response(req) {
                Ok(Some(r)) => {
                    return Ok(SentGoal {
                        id,
                        accepted: r.accepted,
                        stamp: our_time(r.stamp),
                        sent_ns,
                        answered_ns: unix_ns(),
                    });
                }
                Ok(None) => {}
                Err(e) => return Err(self.err("send_goal", e)),
            }
            if Instant::now() >= deadline {
                return Err(TransportError::ServiceTimeout {
                    service: format!("{}/_action/send_goal", self.name),
                    timeout,
                });
            }
            std::thread::sleep(Duration::from_micros(200));
        }
    }

    /// Ask for the result of goal `id` (answered when the goal ends).
    pub fn request_result(&mut self, id: GoalId) -> Result<RmwRequestId, TransportError> {
        self.client
            .request_result(id)
            .map_err(|e| self.err("get_result", e))
    }

    /// The result asked for with `req`, if it has arrived.
    pub fn poll_result(
        &mut self,
        req: RmwRequestId,
    ) -> Result<Option<(GoalStatusEnum, FollowJointTrajectoryResult)>, TransportError> {
        self.client
            .receive_result(req)
            .map_err(|e| self.err("get_result", e))
    }

    /// The newest feedback of goal `id` received since the last call, if any.
    pub fn poll_feedback(
        &mut self,
        id: GoalId,
    ) -> Result<Option<FollowJointTrajectoryFeedback>, TransportError> {
        let mut last = None;
        while let Some(f) = self
            .client
            .receive_feedback(id)
            .map_err(|e| self.err("feedback", e))?
        {
            last = Some(f);
        }
        Ok(last)
    }

    /// Cancel goal `id`; waits up to `timeout` for the answer and returns whether the
    /// server is canceling it.
    pub fn cancel(&mut self, id: GoalId, timeout: Duration) -> Result<bool, TransportError> {
        let req = self
            .client
            .cancel_goal(id)
            .map_err(|e| self.err("cancel_goal", e))?;
        let deadline = Instant::now() + timeout;
        loop {
            match self.client.receive_cancel_response(req) {
                Ok(Some(r)) => return Ok(!r.goals_canceling.is_empty()),
                Ok(None) => {}
                Err(e) => return Err(self.err("cancel_goal", e)),
            }
            if Instant::now() >= deadline {
                return Err(TransportError::ServiceTimeout {
                    service: format!("{}/_action/cancel_goal", self.name),
                    timeout,
                });
            }
            std::thread::sleep(Duration::from_micros(500));
        }
    }
}

/// Publisher of `control_msgs/msg/JointTrajectoryControllerState`.
pub struct StatePublisher {
    topic: String,
    publisher: ros2_client::Publisher<JointTrajectoryControllerState>,
    _node: Arc<Mutex<Node>>,
}

impl StatePublisher {
    /// Publish one state.
    pub fn publish(&mut self, s: &JointTrajectoryControllerState) -> Result<(), TransportError> {
        self.publisher
            .publish(s.clone())
            .map_err(|e| TransportError::Send {
                transport: "ros2",
                topic: self.topic.clone(),
                detail: format!("{e:?}"),
            })
    }
}

impl Ros2Transport {
    /// The `FollowJointTrajectory` action server `action` (absolute name).
    pub fn fjt_server(&mut self, action: &str) -> Result<FjtServer, TransportError> {
        let name = split_name(action)?;
        let node = self.node_handle();
        let server = lock(&node)
            .create_action_server(
                ServiceMapping::Enhanced,
                &name,
                &action_type(),
                ActionServerQosPolicies {
                    goal_service: service_qos(),
                    result_service: service_qos(),
                    cancel_service: service_qos(),
                    feedback_publisher: service_qos(),
                    status_publisher: status_qos(),
                },
            )
            .map_err(|e| create_err("action server", action, e))?;
        Ok(FjtServer {
            name: action.into(),
            server,
            _node: node,
        })
    }

    /// A `FollowJointTrajectory` action client of `action` (absolute name).
    pub fn fjt_client(&mut self, action: &str) -> Result<FjtClient, TransportError> {
        let name = split_name(action)?;
        let node = self.node_handle();
        let client = lock(&node)
            .create_action_client(
                ServiceMapping::Enhanced,
                &name,
                &action_type(),
                ActionClientQosPolicies {
                    goal_service: service_qos(),
                    result_service: service_qos(),
                    cancel_service: service_qos(),
                    feedback_subscription: service_qos(),
                    status_subscription: status_qos(),
                },
            )
            .map_err(|e| create_err("action client", action, e))?;
        Ok(FjtClient {
            name: action.into(),
            client,
            dp: self.domain_participant(),
            _node: node,
        })
    }

    /// A publisher of the controller state on `topic`.
    pub fn controller_state_publisher(
        &mut self,
        topic: &str,
    ) -> Result<StatePublisher, TransportError> {
        let name = split_name(topic)?;
        let profile = qos_profile(Qos::reliable(10));
        let node = self.node_handle();
        let mut n = lock(&node);
        let t = n
            .create_topic(
                &name,
                MessageTypeName::new(CONTROL_MSGS, "JointTrajectoryControllerState"),
                &profile,
            )
            .map_err(|e| create_err("topic", topic, e))?;
        let publisher = n
            .create_publisher(&t, Some(profile))
            .map_err(|e| create_err("publisher", topic, e))?;
        drop(n);
        Ok(StatePublisher {
            topic: topic.into(),
            publisher,
            _node: node,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_names_are_those_of_a_stock_ros2_control_bringup() {
        let n = ControlNames::default();
        assert_eq!(
            n.action(),
            "/joint_trajectory_controller/follow_joint_trajectory"
        );
        assert_eq!(
            n.joint_trajectory(),
            "/joint_trajectory_controller/joint_trajectory"
        );
        assert_eq!(
            n.controller_state(),
            "/joint_trajectory_controller/controller_state"
        );
        assert_eq!(n.wrench(), "/force_torque_sensor_broadcaster/wrench");
        assert_eq!(n.joint_states(), "/joint_states");
        n.check().unwrap();
        let ns = ControlNames {
            namespace: "/robofly/".into(),
            ..ControlNames::default()
        };
        assert_eq!(
            ns.wrench(),
            "/robofly/force_torque_sensor_broadcaster/wrench"
        );
        assert_eq!(ns.joint_states(), "/robofly/joint_states");
        let bad = ControlNames {
            trajectory_controller: "a b".into(),
            ..ControlNames::default()
        };
        assert!(bad.check().is_err());
    }

    #[test]
    fn a_goal_id_is_its_sixteen_bytes() {
        let id = GoalId::new_random();
        let k = goal_key(&id);
        assert_ne!(k, [0u8; 16]);
        assert_eq!(goal_key(&GoalId::ZERO), [0u8; 16]);
        // A cancel request's layout: goal id, then its stamp.
        let mut b = k.to_vec();
        b.extend(5i32.to_le_bytes());
        b.extend(6u32.to_le_bytes());
        let (v, _) = cdr_encoding::from_bytes::<CancelRequestView, LittleEndian>(&b).unwrap();
        assert_eq!(v.goal_id, k);
        assert_eq!(v.stamp, Time { sec: 5, nanosec: 6 });
    }
}
