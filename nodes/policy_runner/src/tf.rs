//! What robot_state_publisher would publish for a robot state: `/tf` with one transform per
//! link (the floating base from the world frame, every other link from its parent link by
//! the URDF tree) and the URDF on `/robot_description`, so Foxglove and RViz draw the robot
//! from a bag.

use msgs::builtin_interfaces::Time;
use msgs::geometry_msgs::{Quaternion, Transform, TransformStamped, Vector3};
use msgs::std_msgs::{self, Header};
use msgs::tf2_msgs::TFMessage;
use nalgebra::Isometry3;
use robot_model::{KinematicState, RobotModel};

/// `/tf` for `state`: `world_frame` → root link, then parent link → child link for every
/// other link (so as many transforms as the model has links), all stamped `stamp`.
pub fn robot_tf(
    model: &RobotModel,
    state: &KinematicState,
    stamp: Time,
    world_frame: &str,
) -> TFMessage {
    let stamped = |parent: &str, child: &str, pose: &Isometry3<f64>| TransformStamped {
        header: Header {
            stamp,
            frame_id: parent.to_string(),
        },
        child_frame_id: child.to_string(),
        transform: transform(pose),
    };
    let root = stamped(world_frame, &model.root().name, &state.root_pose);
    let links = model
        .joint_transforms(state)
        .into_iter()
        .map(|(parent, child, pose)| {
            stamped(&model.link(parent).name, &model.link(child).name, &pose)
        });
    TFMessage {
        transforms: std::iter::once(root).chain(links).collect(),
    }
}

/// `/robot_description`: the model's URDF text.
pub fn robot_description(model: &RobotModel) -> std_msgs::String {
    std_msgs::String {
        data: model.urdf().to_string(),
    }
}

/// A pose as a geometry_msgs/Transform.
pub fn transform(pose: &Isometry3<f64>) -> Transform {
    let (t, q) = (pose.translation.vector, pose.rotation);
    Transform {
        translation: Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_transform_per_link_from_its_parent_and_the_base_from_the_world() {
        let model = RobotModel::digit();
        let state = model.standing_state();
        let tf = robot_tf(&model, &state, Time { sec: 3, nanosec: 4 }, "odom");
        assert_eq!(tf.transforms.len(), model.links().len());
        let root = &tf.transforms[0];
        assert_eq!(
            (root.header.frame_id.as_str(), root.child_frame_id.as_str()),
            ("odom", model.root().name.as_str())
        );
        assert!((root.transform.translation.z - state.root_pose.translation.z).abs() < 1e-12);
        // Every child once; every parent is the world or a child named before it.
        let mut seen = vec!["odom".to_string()];
        for t in &tf.transforms {
            assert!(
                seen.contains(&t.header.frame_id),
                "{} before its parent",
                t.child_frame_id
            );
            assert!(
                !seen.contains(&t.child_frame_id),
                "{} twice",
                t.child_frame_id
            );
            assert_eq!(t.header.stamp, Time { sec: 3, nanosec: 4 });
            seen.push(t.child_frame_id.clone());
        }
        assert!(robot_description(&model).data.contains("<robot"));
    }
}
