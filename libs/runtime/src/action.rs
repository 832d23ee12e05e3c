//! ROS 2 action servers that a node's own loop polls: goals are answered at once (accepted or
//! rejected), feedback and results go out when the node has them, cancel requests are handed
//! to the node to honour. Nothing here waits on a client, so serving an action never blocks
//! the node's other messages.
//!
//! The action's services and topics are those ROS names them: `<action>/_action/send_goal`,
//! `…/cancel_goal`, `…/get_result` and the topics `…/feedback` and `…/status` (reliable +
//! transient local, depth 1, as rcl_action publishes it). Goal states follow rcl_action:
//! accepted → executing → (canceling →) succeeded / canceled / aborted; a finished goal's
//! result stays available for [`RESULT_TIMEOUT`] (rcl_action's default result timeout), and
//! a result asked for before the goal ends is sent when it does.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use msgs::Message;
use msgs::action_msgs::{GoalInfo, GoalStatus, GoalStatusArray};
use msgs::builtin_interfaces::Time;
use msgs::unique_identifier_msgs::UUID;
use ros2_client::action::{self as ros_action, ActionServerQosPolicies, GoalStatusEnum};
use ros2_client::action_msgs::{CancelGoalResponse, CancelGoalResponseEnum};
use ros2_client::{ActionTypeName, RmwRequestId, ServiceMapping, builtin_interfaces};
use serde::{Deserialize, Serialize};

use crate::{Node, RuntimeError};

/// How long a finished goal's result stays available (rcl_action's default, 15 min).
pub const RESULT_TIMEOUT: Duration = Duration::from_secs(15 * 60);

/// A project message as ros2-client's action types want it: ros2-client has a `Message` trait
/// of its own; the wire form is the message's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Wire<M>(pub M);

impl<M: Message> ros2_client::Message for Wire<M> {}

/// How an action's (and any service's) requests and replies carry the request id on DDS,
/// which must be the clients' RMW's: ros2-client serves one mapping per server.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RpcMapping {
    /// rmw_cyclonedds_cpp: a 16-byte header (client id, sequence number) before each request
    /// and reply.
    Cyclone,
    /// rmw_fastrtps_cpp (ROS 2's default RMW) and rmw_connextdds: DDS-RPC "enhanced", the id
    /// in the sample's inline QoS.
    Enhanced,
}

/// A name that is none of [`RpcMapping::NAMES`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "'{0}' is not an RPC mapping: use 'cyclone' (clients on rmw_cyclonedds_cpp) or 'enhanced' (rmw_fastrtps_cpp, rmw_connextdds)"
)]
pub struct UnknownRpcMapping(pub String);

impl RpcMapping {
    /// The parameter values: `cyclone`, `enhanced`.
    pub const NAMES: &'static [&'static str] = &["cyclone", "enhanced"];

    /// Parses a parameter value; the error names the accepted ones.
    pub fn parse(s: &str) -> Result<RpcMapping, UnknownRpcMapping> {
        match s {
            "cyclone" => Ok(RpcMapping::Cyclone),
            "enhanced" => Ok(RpcMapping::Enhanced),
            other => Err(UnknownRpcMapping(other.into())),
        }
    }

    fn service_mapping(self) -> ServiceMapping {
        match self {
            RpcMapping::Cyclone => ServiceMapping::Cyclone,
            RpcMapping::Enhanced => ServiceMapping::Enhanced,
        }
    }
}

/// How a goal ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalEnd {
    /// Done as asked.
    Succeeded,
    /// Stopped on a cancel request.
    Canceled,
    /// The server could not finish it.
    Aborted,
}

impl GoalEnd {
    fn status(self) -> i8 {
        match self {
            GoalEnd::Succeeded => GoalStatus::STATUS_SUCCEEDED,
            GoalEnd::Canceled => GoalStatus::STATUS_CANCELED,
            GoalEnd::Aborted => GoalStatus::STATUS_ABORTED,
        }
    }
}

/// A goal a client sent; answer it with [`ActionServer::accept`] or [`ActionServer::reject`].
#[derive(Debug)]
pub struct NewGoal<G> {
    /// The client's id of the goal.
    pub id: UUID,
    /// What the client asks for.
    pub goal: G,
    request: RmwRequestId,
}

/// A client asks to cancel goals; answer with [`ActionServer::answer_cancel`].
#[derive(Debug)]
pub struct CancelRequest {
    /// The goals the request covers that are still accepted or executing (ROS's rule: a zero
    /// id and zero stamp is every goal, a stamp every goal accepted at or before it, an id
    /// that goal).
    pub goals: Vec<UUID>,
    /// Why none can be canceled when `goals` is empty (CancelGoal's return code).
    empty_code: CancelGoalResponseEnum,
    request: RmwRequestId,
}

/// What a client asked for.
#[derive(Debug)]
pub enum ActionRequest<G> {
    /// A new goal.
    Goal(NewGoal<G>),
    /// A cancel request.
    Cancel(CancelRequest),
}

struct Goal<R> {
    info: GoalInfo,
    status: i8,
    result: Option<R>,
    /// get_result requests waiting for the result.
    waiting: Vec<RmwRequestId>,
    finished: Option<Instant>,
}

impl<R> Goal<R> {
    fn is_live(&self) -> bool {
        matches!(
            self.status,
            GoalStatus::STATUS_ACCEPTED
                | GoalStatus::STATUS_EXECUTING
                | GoalStatus::STATUS_CANCELING
        )
    }
}

/// An action server of goal `G`, result `R` and feedback `F`, polled by the node.
pub struct ActionServer<G: Message, R: Message, F: Message> {
    inner: ros_action::ActionServer<Wire<G>, Wire<R>, Wire<F>>,
    goals: BTreeMap<UUID, Goal<R>>,
    clock: crate::clock::Clock,
    name: String,
}

impl Node {
    /// Serves the action `name` (relative names resolve in the node's namespace; `-r`
    /// remaps it) of type `pkg/action/Type`, with requests framed as `mapping` says.
    pub fn action_server<G: Message, R: Message, F: Message>(
        &mut self,
        name: &str,
        type_name: &str,
        mapping: RpcMapping,
    ) -> Result<ActionServer<G, R, F>, RuntimeError> {
        let t = msgs::TypeName::parse(type_name)
            .ok()
            .filter(|t| t.interface == msgs::Interface::Action)
            .ok_or_else(|| {
                RuntimeError::Topic(name.into(), format!("'{type_name}' is not pkg/action/Type"))
            })?;
        let resolved = self.resolve_remapped(name);
        let action_name = crate::names::parse_topic_name(&resolved)?;
        // rcl_action's defaults: services and feedback as any reliable topic, the status
        // latched so that a client that joins late sees its goal's state.
        let qos = ActionServerQosPolicies {
            goal_service: crate::qos::reliable(),
            result_service: crate::qos::reliable(),
            cancel_service: crate::qos::reliable(),
            feedback_publisher: crate::qos::reliable(),
            status_publisher: crate::qos::latched(),
        };
        let clock = self.clock();
        let inner = self
            .inner()
            .create_action_server::<Wire<G>, Wire<R>, Wire<F>>(
                mapping.service_mapping(),
                &action_name,
                &ActionTypeName::new(&t.package, &t.name),
                qos,
            )
            .map_err(|e| RuntimeError::Dds(format!("action {resolved}: {e:?}")))?;
        Ok(ActionServer {
            inner,
            goals: BTreeMap::new(),
            clock,
            name: resolved,
        })
    }
}

impl<G: Message, R: Message, F: Message> ActionServer<G, R, F> {
    /// The action's absolute name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The next goal or cancel request, if one arrived; answers result requests on the way
    /// and forgets results older than [`RESULT_TIMEOUT`].
    pub fn next_request(&mut self) -> Result<Option<ActionRequest<G>>, RuntimeError> {
        self.answer_result_requests()?;
        self.expire_results();
        if let Some((request, r)) = self.inner.receive_goal().map_err(dds)? {
            let id: UUID = recode(&r.goal_id)?;
            if self.goals.contains_key(&id) {
                // A goal id is the client's promise of a new goal; a repeat is not one.
                tracing::warn!(action = %self.name, goal = %id.hex(), "goal id already used; rejected");
                self.respond_to_goal(request, false, Time::default())?;
                return Ok(None);
            }
            return Ok(Some(ActionRequest::Goal(NewGoal {
                id,
                goal: r.goal.0,
                request,
            })));
        }
        if let Some((request, r)) = self.inner.receive_cancel_request().map_err(dds)? {
            // ros2-client keeps the request's field crate-private; its wire form is a GoalInfo.
            let wanted: GoalInfo = recode(&r)?;
            return Ok(Some(ActionRequest::Cancel(
                self.cancel_request(request, wanted),
            )));
        }
        Ok(None)
    }

    fn cancel_request(&self, request: RmwRequestId, wanted: GoalInfo) -> CancelRequest {
        let every = wanted.goal_id == UUID::ZERO;
        let by_stamp = wanted.stamp != Time::default();
        let covers = |id: &UUID, g: &Goal<R>| {
            (every && !by_stamp)
                || (!every && *id == wanted.goal_id)
                || (by_stamp && g.info.stamp <= wanted.stamp)
        };
        let goals: Vec<UUID> = self
            .goals
            .iter()
            .filter(|(id, g)| {
                matches!(
                    g.status,
                    GoalStatus::STATUS_ACCEPTED | GoalStatus::STATUS_EXECUTING
                ) && covers(id, g)
            })
            .map(|(id, _)| *id)
            .collect();
        let empty_code = match self.goals.get(&wanted.goal_id) {
            _ if every => CancelGoalResponseEnum::Rejected,
            None => CancelGoalResponseEnum::UnknownGoal,
            Some(g) if !g.is_live() => CancelGoalResponseEnum::GoalTerminated,
            Some(_) => CancelGoalResponseEnum::Rejected,
        };
        CancelRequest {
            goals,
            empty_code,
            request,
        }
    }

    /// Accepts a goal (state accepted, stamped now); the node must end it with [`Self::finish`].
    pub fn accept(&mut self, goal: NewGoal<G>) -> Result<UUID, RuntimeError> {
        let stamp = self.clock.now();
        self.goals.insert(
            goal.id,
            Goal {
                info: GoalInfo {
                    goal_id: goal.id,
                    stamp,
                },
                status: GoalStatus::STATUS_ACCEPTED,
                result: None,
                waiting: Vec::new(),
                finished: None,
            },
        );
        self.respond_to_goal(goal.request, true, stamp)?;
        self.publish_status()?;
        Ok(goal.id)
    }

    /// Rejects a goal (the reply has no room for a reason: the node logs it).
    pub fn reject(&mut self, goal: NewGoal<G>) -> Result<(), RuntimeError> {
        self.respond_to_goal(goal.request, false, self.clock.now())
    }

    /// An accepted goal starts executing.
    pub fn execute(&mut self, id: &UUID) -> Result<(), RuntimeError> {
        match self.goals.get_mut(id) {
            Some(g) if g.status == GoalStatus::STATUS_ACCEPTED => {
                g.status = GoalStatus::STATUS_EXECUTING;
                self.publish_status()
            }
            _ => Ok(()),
        }
    }

    /// Feedback of a live goal (ignored for any other).
    pub fn feedback(&mut self, id: &UUID, feedback: F) -> Result<(), RuntimeError> {
        if !self.goals.get(id).is_some_and(Goal::is_live) {
            return Ok(());
        }
        let goal_id = recode(id)?;
        self.inner
            .send_feedback(goal_id, Wire(feedback))
            .map_err(|e| RuntimeError::Dds(format!("{}: feedback: {e:?}", self.name)))
    }

    /// Answers a cancel request: `canceling` are the goals (of those it asked for) that will
    /// stop; they go to state canceling until [`Self::finish`] ends them.
    pub fn answer_cancel(
        &mut self,
        request: CancelRequest,
        canceling: &[UUID],
    ) -> Result<(), RuntimeError> {
        let mut infos = Vec::new();
        for id in canceling {
            if let Some(g) = self.goals.get_mut(id).filter(|g| g.is_live()) {
                if g.status != GoalStatus::STATUS_CANCELING {
                    g.status = GoalStatus::STATUS_CANCELING;
                }
                infos.push(recode::<_, ros_action::GoalInfo>(&g.info)?);
            }
        }
        let return_code = if infos.is_empty() {
            request.empty_code
        } else {
            CancelGoalResponseEnum::None
        };
        self.publish_status()?;
        self.inner
            .send_cancel_response(
                request.request,
                CancelGoalResponse {
                    return_code,
                    goals_canceling: infos,
                },
            )
            .map_err(|e| RuntimeError::Dds(format!("{}: cancel reply: {e:?}", self.name)))
    }

    /// Ends a live goal with its result, which goes to every client that asked for it (now
    /// or later).
    pub fn finish(&mut self, id: &UUID, end: GoalEnd, result: R) -> Result<(), RuntimeError> {
        let Some(g) = self.goals.get_mut(id).filter(|g| g.is_live()) else {
            return Ok(());
        };
        g.status = end.status();
        g.result = Some(result);
        g.finished = Some(Instant::now());
        let waiting = std::mem::take(&mut g.waiting);
        for request in waiting {
            self.send_result(request, id)?;
        }
        self.publish_status()
    }

    /// The goals the server knows (live and finished) with their `STATUS_*`.
    pub fn statuses(&self) -> Vec<(UUID, i8)> {
        self.goals.iter().map(|(id, g)| (*id, g.status)).collect()
    }

    fn respond_to_goal(
        &self,
        request: RmwRequestId,
        accepted: bool,
        stamp: Time,
    ) -> Result<(), RuntimeError> {
        self.inner
            .send_goal_response(
                request,
                ros_action::SendGoalResponse {
                    accepted,
                    stamp: builtin_interfaces::Time::new(stamp.sec, stamp.nanosec),
                },
            )
            .map_err(|e| RuntimeError::Dds(format!("{}: goal reply: {e:?}", self.name)))
    }

    fn answer_result_requests(&mut self) -> Result<(), RuntimeError> {
        while let Some((request, r)) = self.inner.receive_result_request().map_err(dds)? {
            let id: UUID = recode(&r.goal_id)?;
            match self.goals.get_mut(&id) {
                Some(g) if g.result.is_none() => g.waiting.push(request),
                // Finished, or unknown (answered with STATUS_UNKNOWN, as rcl_action does).
                _ => self.send_result(request, &id)?,
            }
        }
        Ok(())
    }

    fn send_result(&self, request: RmwRequestId, id: &UUID) -> Result<(), RuntimeError> {
        let (status, result) = match self.goals.get(id) {
            Some(Goal {
                status,
                result: Some(r),
                ..
            }) => (*status, r.clone()),
            _ => (GoalStatus::STATUS_UNKNOWN, R::default()),
        };
        self.inner
            .send_result(
                request,
                ros_action::GetResultResponse {
                    status: status_enum(status),
                    result: Wire(result),
                },
            )
            .map_err(|e| RuntimeError::Dds(format!("{}: result reply: {e:?}", self.name)))
    }

    fn expire_results(&mut self) {
        let before = self.goals.len();
        self.goals
            .retain(|_, g| g.finished.is_none_or(|t| t.elapsed() < RESULT_TIMEOUT));
        if self.goals.len() != before {
            let _ = self.publish_status();
        }
    }

    fn publish_status(&self) -> Result<(), RuntimeError> {
        let array = GoalStatusArray {
            status_list: self
                .goals
                .values()
                .map(|g| GoalStatus {
                    goal_info: g.info,
                    status: g.status,
                })
                .collect(),
        };
        let array: ros2_client::action_msgs::GoalStatusArray = recode(&array)?;
        self.inner
            .send_goal_statuses(array)
            .map_err(|e| RuntimeError::Dds(format!("{}: status: {e:?}", self.name)))
    }
}

fn status_enum(status: i8) -> GoalStatusEnum {
    match status {
        GoalStatus::STATUS_ACCEPTED => GoalStatusEnum::Accepted,
        GoalStatus::STATUS_EXECUTING => GoalStatusEnum::Executing,
        GoalStatus::STATUS_CANCELING => GoalStatusEnum::Canceling,
        GoalStatus::STATUS_SUCCEEDED => GoalStatusEnum::Succeeded,
        GoalStatus::STATUS_CANCELED => GoalStatusEnum::Canceled,
        GoalStatus::STATUS_ABORTED => GoalStatusEnum::Aborted,
        _ => GoalStatusEnum::Unknown,
    }
}

/// ros2-client's twins of action_msgs and ours share the wire form (see [`msgs::cdr::recode`]).
fn recode<A: Serialize, B: serde::de::DeserializeOwned>(a: &A) -> Result<B, RuntimeError> {
    msgs::cdr::recode(a).map_err(|e| RuntimeError::Dds(format!("action message: {e}")))
}

fn dds(e: ros2_client::ReadError) -> RuntimeError {
    RuntimeError::Dds(format!("action request: {e:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn our_action_msgs_and_ros2_clients_have_one_wire_form() {
        let info = GoalInfo {
            goal_id: UUID {
                uuid: std::array::from_fn(|i| i as u8 + 1),
            },
            stamp: Time {
                sec: 12,
                nanosec: 345,
            },
        };
        let theirs: ros_action::GoalInfo = recode(&info).unwrap();
        assert_eq!(
            format!("{:?}", theirs.goal_id),
            "0102030405060708090a0b0c0d0e0f10"
        );
        assert_eq!(theirs.stamp, builtin_interfaces::Time::new(12, 345));
        let back: GoalInfo = recode(&theirs).unwrap();
        assert_eq!(back, info);
        let array = GoalStatusArray {
            status_list: vec![GoalStatus {
                goal_info: info,
                status: GoalStatus::STATUS_CANCELING,
            }],
        };
        let theirs: ros2_client::action_msgs::GoalStatusArray = recode(&array).unwrap();
        assert_eq!(theirs.status_list[0].status, GoalStatusEnum::Canceling);
        assert_eq!(
            status_enum(GoalStatus::STATUS_ABORTED),
            GoalStatusEnum::Aborted
        );
    }

    #[test]
    fn rpc_mappings_parse_and_a_bad_one_is_named() {
        assert_eq!(RpcMapping::parse("cyclone"), Ok(RpcMapping::Cyclone));
        assert_eq!(RpcMapping::parse("enhanced"), Ok(RpcMapping::Enhanced));
        let e = RpcMapping::parse("fastdds").unwrap_err();
        assert_eq!(e, UnknownRpcMapping("fastdds".into()));
        let e = e.to_string();
        assert!(e.contains("'fastdds'") && e.contains("cyclone"), "{e}");
    }
}
