//! wia_msgs: the project's own messages. Their ROS 2 definitions are `msgs/msg/*.msg` and
//! `msgs/action/*.action` (an interface package that colcon builds for rclpy users); these
//! are the Rust twins.

use crate::geometry_msgs::Point;
use crate::ros_message;
use crate::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// An enum whose values travel as words in a string field of a message: each variant's
/// word, `as_str`, `from_wire` and `Display` from one table.
macro_rules! wire_words {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident => $word:literal,)+ }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vdoc])* $variant,)+
        }

        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant,)+];

            /// The word on the wire.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $word,)+
                }
            }

            /// The value a wire word names, if any.
            pub fn from_wire(word: &str) -> Option<$name> {
                $name::ALL.iter().copied().find(|v| v.as_str() == word)
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

wire_words! {
    /// The state of a training job (`TrainProgress::state`, `TrainSkillResult::state`).
    TrainState {
        /// Accepted, waiting for the worker.
        Queued => "queued",
        /// Training (one message per iteration).
        Running => "running",
        /// Trained, evaluated, announced on `skill_ready`.
        Done => "done",
        /// Stopped by `train_cancel` (or shutdown); a checkpoint was written if training had
        /// begun.
        Cancelled => "cancelled",
        /// Could not run or failed while running; `message` says why.
        Failed => "failed",
    }
}

impl TrainState {
    /// Whether a job in this state is over.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            TrainState::Done | TrainState::Cancelled | TrainState::Failed
        )
    }

    /// Whether a wire word names a state in which a job is over.
    pub fn is_terminal_word(word: &str) -> bool {
        TrainState::from_wire(word).is_some_and(TrainState::is_terminal)
    }
}

wire_words! {
    /// What refine_chat says of a request (`RefineResult::status`).
    RefineStatus {
        /// Refined; the motion prompt is out and the reference awaited.
        Refined => "refined",
        /// A repeat of the previous command within the window: nothing new.
        Repeat => "repeat",
        /// Reference ready; waiting for the running job to finish.
        Queued => "queued",
        /// The train request is out.
        Training => "training",
        /// Replaced by a newer request before it trained.
        Superseded => "superseded",
        /// The trainer announced the skill.
        Done => "done",
        /// Training was cancelled (`/train_cancel` or a trainer shutdown).
        Cancelled => "cancelled",
        /// Something failed; the message says what.
        Failed => "failed",
        /// Refused: more new commands in the last minute than `max_commands_per_minute`.
        RateLimited => "rate_limited",
    }
}

/// wia_msgs/msg/HumanMotion: a human motion clip on the 22-joint skeleton, frame-major.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanMotion {
    pub header: Header,
    pub request_id: String,
    pub prompt: String,
    pub fps: f32,
    pub frame_count: u32,
    pub joint_names: Vec<String>,
    pub positions: Vec<Point>,
}
ros_message!(HumanMotion, "wia_msgs/msg/HumanMotion");

/// wia_msgs/msg/TrainRequest: train (or continue) a skill; empty strings mean "not given".
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainRequest {
    pub header: Header,
    pub request_id: String,
    pub skill_name: String,
    pub prompt: String,
    pub reference_path: String,
    pub init_checkpoint: String,
    pub budget_steps: u64,
}
ros_message!(TrainRequest, "wia_msgs/msg/TrainRequest");

/// wia_msgs/msg/TrainProgress: one training request's state and latest metrics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainProgress {
    pub header: Header,
    pub request_id: String,
    pub skill_name: String,
    pub state: String,
    pub steps: u64,
    pub budget_steps: u64,
    pub mean_reward: f64,
    pub tracking_error_m: f64,
    pub fall_fraction: f64,
    pub message: String,
}
ros_message!(TrainProgress, "wia_msgs/msg/TrainProgress");

/// wia_msgs/msg/SkillReady: a trained skill joined the skill library.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SkillReady {
    pub header: Header,
    pub request_id: String,
    pub skill_name: String,
    pub prompt: String,
    pub checkpoint: String,
    pub steps: u64,
    pub fall_rate: f64,
    pub tracking_error_m: f64,
}
ros_message!(SkillReady, "wia_msgs/msg/SkillReady");

/// wia_msgs/msg/RefineResult: refine_chat's answer to one command.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RefineResult {
    pub header: Header,
    pub request_id: String,
    pub status: String,
    pub message: String,
    pub command: String,
    pub prompt: String,
    pub has_closest: bool,
    pub closest_prompt_in_history: String,
    pub init_checkpoint: String,
    pub motion_history: Vec<String>,
    pub backend: String,
}
ros_message!(RefineResult, "wia_msgs/msg/RefineResult");

/// wia_msgs/msg/MotionPrompt: a motion description for text_to_motion, with its request id.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MotionPrompt {
    pub header: Header,
    pub request_id: String,
    pub prompt: String,
}
ros_message!(MotionPrompt, "wia_msgs/msg/MotionPrompt");

/// wia_msgs/msg/ReferenceReady: the retarget node wrote one request's reference motion
/// (`reference_path` empty and `message` set when it could not).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReferenceReady {
    pub header: Header,
    pub request_id: String,
    pub prompt: String,
    pub reference_path: String,
    pub frames: u32,
    pub ee_error_mean_m: f64,
    pub message: String,
}
ros_message!(ReferenceReady, "wia_msgs/msg/ReferenceReady");

/// wia_msgs/action/TrainSkill goal: a TrainRequest without its header (see
/// `msgs/action/TrainSkill.action`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainSkillGoal {
    pub request_id: String,
    pub skill_name: String,
    pub prompt: String,
    pub reference_path: String,
    pub init_checkpoint: String,
    pub budget_steps: u64,
}
ros_message!(TrainSkillGoal, "wia_msgs/action/TrainSkill_Goal");

/// wia_msgs/action/TrainSkill result: how the job ended.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainSkillResult {
    pub request_id: String,
    pub skill_name: String,
    pub state: String,
    pub checkpoint: String,
    pub steps: u64,
    pub budget_steps: u64,
    pub mean_reward: f64,
    pub fall_fraction: f64,
    pub tracking_error_m: f64,
    pub message: String,
}
ros_message!(TrainSkillResult, "wia_msgs/action/TrainSkill_Result");

/// wia_msgs/action/TrainSkill feedback: one per state change and per PPO iteration.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainSkillFeedback {
    pub request_id: String,
    pub state: String,
    pub iteration: u32,
    pub steps: u64,
    pub budget_steps: u64,
    pub mean_reward: f64,
    pub fall_fraction: f64,
    pub steps_per_s: f64,
    pub message: String,
}
ros_message!(TrainSkillFeedback, "wia_msgs/action/TrainSkill_Feedback");

/// wia_msgs/action/TrainSkill_FeedbackMessage: what `/train_skill/_action/feedback` carries.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainSkillFeedbackMessage {
    pub goal_id: crate::unique_identifier_msgs::UUID,
    pub feedback: TrainSkillFeedback,
}
ros_message!(
    TrainSkillFeedbackMessage,
    "wia_msgs/action/TrainSkill_FeedbackMessage"
);
