//! The 22-joint SMPL skeleton that HumanML3D uses: joint order, parents, kinematic
//! chains, a default set of bone lengths, and forward kinematics.
//!
//! Coordinates are the project's (ROS REP 103): metres, z up, x forward, y to the
//! person's left. The rest pose is SMPL's T-pose (arms out to the sides).

use nalgebra::{UnitQuaternion, Vector3};

/// Number of joints.
pub const NUM_JOINTS: usize = 22;

/// Frames per second of HumanML3D motion (and of everything in this crate).
pub const FPS: f32 = 20.0;

/// Joint indices, in HumanML3D's (SMPL's) order.
#[allow(missing_docs)]
pub mod joint {
    pub const PELVIS: usize = 0;
    pub const LEFT_HIP: usize = 1;
    pub const RIGHT_HIP: usize = 2;
    pub const SPINE1: usize = 3;
    pub const LEFT_KNEE: usize = 4;
    pub const RIGHT_KNEE: usize = 5;
    pub const SPINE2: usize = 6;
    pub const LEFT_ANKLE: usize = 7;
    pub const RIGHT_ANKLE: usize = 8;
    pub const SPINE3: usize = 9;
    pub const LEFT_FOOT: usize = 10;
    pub const RIGHT_FOOT: usize = 11;
    pub const NECK: usize = 12;
    pub const LEFT_COLLAR: usize = 13;
    pub const RIGHT_COLLAR: usize = 14;
    pub const HEAD: usize = 15;
    pub const LEFT_SHOULDER: usize = 16;
    pub const RIGHT_SHOULDER: usize = 17;
    pub const LEFT_ELBOW: usize = 18;
    pub const RIGHT_ELBOW: usize = 19;
    pub const LEFT_WRIST: usize = 20;
    pub const RIGHT_WRIST: usize = 21;
}

/// Joint names, in order.
pub const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "pelvis",
    "left_hip",
    "right_hip",
    "spine1",
    "left_knee",
    "right_knee",
    "spine2",
    "left_ankle",
    "right_ankle",
    "spine3",
    "left_foot",
    "right_foot",
    "neck",
    "left_collar",
    "right_collar",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
];

/// Parent of each joint (`None` for the pelvis, the root).
pub const PARENTS: [Option<usize>; NUM_JOINTS] = [
    None,
    Some(0),
    Some(0),
    Some(0),
    Some(1),
    Some(2),
    Some(3),
    Some(4),
    Some(5),
    Some(6),
    Some(7),
    Some(8),
    Some(9),
    Some(9),
    Some(9),
    Some(12),
    Some(13),
    Some(14),
    Some(16),
    Some(17),
    Some(18),
    Some(19),
];

/// HumanML3D's kinematic chains (`t2m_kinematic_chain`): right leg, left leg, spine to
/// head, right arm, left arm. The 6D rotation features are computed along these.
pub const KINEMATIC_CHAINS: [&[usize]; 5] = [
    &[0, 2, 5, 8, 11],
    &[0, 1, 4, 7, 10],
    &[0, 3, 6, 9, 12, 15],
    &[9, 14, 17, 19, 21],
    &[9, 13, 16, 18, 20],
];

/// Index of a joint by its name, if it is one of the 22.
pub fn joint_index(name: &str) -> Option<usize> {
    JOINT_NAMES.iter().position(|n| *n == name)
}

/// Bone offsets of the default skeleton: each joint's position relative to its parent
/// in the T-pose, metres, z up, x forward, y left. Proportions follow the SMPL neutral
/// body HumanML3D retargets everything to (standing height about 1.7 m, pelvis about
/// 0.94 m above the floor when standing).
const DEFAULT_OFFSETS: [[f64; 3]; NUM_JOINTS] = [
    [0.0, 0.0, 0.0],       // pelvis
    [0.0, 0.06, -0.085],   // left_hip
    [0.0, -0.06, -0.085],  // right_hip
    [-0.03, 0.0, 0.11],    // spine1
    [0.0, 0.0, -0.385],    // left_knee
    [0.0, 0.0, -0.385],    // right_knee
    [0.02, 0.0, 0.135],    // spine2
    [-0.03, 0.0, -0.41],   // left_ankle
    [-0.03, 0.0, -0.41],   // right_ankle
    [0.0, 0.0, 0.055],     // spine3
    [0.12, 0.015, -0.06],  // left_foot (ball of the foot)
    [0.12, -0.015, -0.06], // right_foot
    [-0.02, 0.0, 0.21],    // neck
    [-0.02, 0.075, 0.115], // left_collar
    [-0.02, -0.075, 0.115],
    [0.05, 0.0, 0.09],     // head
    [-0.01, 0.12, 0.045],  // left_shoulder
    [-0.01, -0.12, 0.045], // right_shoulder
    [0.0, 0.26, 0.0],      // left_elbow
    [0.0, -0.26, 0.0],     // right_elbow
    [0.0, 0.25, 0.0],      // left_wrist
    [0.0, -0.25, 0.0],     // right_wrist
];

/// A skeleton: the 22 joints' rest offsets from their parents.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    /// Offset of each joint from its parent in the rest (T) pose, metres, REP 103 axes.
    pub offsets: [Vector3<f64>; NUM_JOINTS],
}

impl Default for Skeleton {
    fn default() -> Self {
        Self {
            offsets: DEFAULT_OFFSETS.map(|o| Vector3::new(o[0], o[1], o[2])),
        }
    }
}

impl Skeleton {
    /// Length of the bone from each joint's parent to the joint (0 for the pelvis).
    pub fn bone_lengths(&self) -> [f64; NUM_JOINTS] {
        self.offsets.map(|o| o.norm())
    }

    /// Hip-to-ankle length of a straight leg (thigh plus shank).
    pub fn leg_length(&self) -> f64 {
        self.offsets[joint::LEFT_KNEE].norm() + self.offsets[joint::LEFT_ANKLE].norm()
    }

    /// Joint positions of the rest pose with the pelvis at `root`.
    pub fn rest_pose(&self, root: Vector3<f64>) -> [Vector3<f64>; NUM_JOINTS] {
        self.forward_kinematics(root, &[UnitQuaternion::identity(); NUM_JOINTS])
    }

    /// Forward kinematics: joint positions from the root position and each joint's
    /// rotation relative to its parent's frame (`local[0]` is the pelvis orientation).
    /// A joint's rotation turns the bones to its children.
    pub fn forward_kinematics(
        &self,
        root: Vector3<f64>,
        local: &[UnitQuaternion<f64>; NUM_JOINTS],
    ) -> [Vector3<f64>; NUM_JOINTS] {
        let (pos, _) = self.forward_kinematics_full(root, local);
        pos
    }

    /// Forward kinematics that also returns each joint's global rotation.
    pub fn forward_kinematics_full(
        &self,
        root: Vector3<f64>,
        local: &[UnitQuaternion<f64>; NUM_JOINTS],
    ) -> (
        [Vector3<f64>; NUM_JOINTS],
        [UnitQuaternion<f64>; NUM_JOINTS],
    ) {
        let mut pos = [Vector3::zeros(); NUM_JOINTS];
        let mut global = [UnitQuaternion::identity(); NUM_JOINTS];
        // Parents always precede children in SMPL order, so one pass suffices.
        for j in 0..NUM_JOINTS {
            match PARENTS[j] {
                None => {
                    pos[j] = root;
                    global[j] = local[j];
                }
                Some(p) => {
                    pos[j] = pos[p] + global[p] * self.offsets[j];
                    global[j] = global[p] * local[j];
                }
            }
        }
        (pos, global)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_precede_children_and_chains_follow_parents() {
        for (j, p) in PARENTS.iter().enumerate() {
            if let Some(p) = p {
                assert!(*p < j);
            }
        }
        for chain in KINEMATIC_CHAINS {
            for w in chain.windows(2) {
                assert_eq!(PARENTS[w[1]], Some(w[0]));
            }
        }
        assert_eq!(joint_index("right_wrist"), Some(joint::RIGHT_WRIST));
    }

    #[test]
    fn default_skeleton_is_human_sized_and_symmetric() {
        let s = Skeleton::default();
        let rest = s.rest_pose(Vector3::zeros());
        // Left side has +y, right side -y, mirrored.
        for (l, r) in [
            (1, 2),
            (4, 5),
            (7, 8),
            (10, 11),
            (13, 14),
            (16, 17),
            (18, 19),
            (20, 21),
        ] {
            assert!(rest[l].y > 0.0 && rest[r].y < 0.0);
            assert!((rest[l].y + rest[r].y).abs() < 1e-9);
        }
        let height = rest[joint::HEAD].z - rest[joint::LEFT_FOOT].z;
        assert!((1.4..1.8).contains(&height), "head above toes {height}");
        let lens = s.bone_lengths();
        assert!(lens[1..].iter().all(|l| *l > 0.04));
    }

    #[test]
    fn forward_kinematics_keeps_bone_lengths() {
        let s = Skeleton::default();
        let mut local = [UnitQuaternion::identity(); NUM_JOINTS];
        for (j, q) in local.iter_mut().enumerate() {
            *q = UnitQuaternion::from_euler_angles(0.1 * j as f64, -0.2, 0.3);
        }
        let pos = s.forward_kinematics(Vector3::new(1.0, 2.0, 0.9), &local);
        let lens = s.bone_lengths();
        for j in 1..NUM_JOINTS {
            let p = PARENTS[j].unwrap();
            assert!(((pos[j] - pos[p]).norm() - lens[j]).abs() < 1e-12);
        }
    }
}
