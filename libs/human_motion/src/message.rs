//! A motion as the `wia_msgs/HumanMotion` message that text_to_motion publishes and retarget
//! reads (HumanML3D joint order, frame-major positions). Reading one back, with its checks,
//! is the consumer's: `retarget::input::motion_from_msg`.

use msgs::geometry_msgs::Point;
use msgs::std_msgs::Header;
use msgs::wia_msgs::HumanMotion;

use crate::Motion;
use crate::skeleton::JOINT_NAMES;

impl Motion {
    /// The message of this motion for request `request_id` and its `prompt`.
    pub fn to_message(&self, request_id: &str, prompt: &str, header: Header) -> HumanMotion {
        HumanMotion {
            header,
            request_id: request_id.into(),
            prompt: prompt.into(),
            fps: self.fps,
            frame_count: self.num_frames() as u32,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            positions: self
                .frames
                .iter()
                .flat_map(|f| {
                    f.iter().map(|p| Point {
                        x: p[0] as f64,
                        y: p[1] as f64,
                        z: p[2] as f64,
                    })
                })
                .collect(),
        }
    }
}
