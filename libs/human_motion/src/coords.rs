//! The one place where HumanML3D's coordinates meet the project's.
//!
//! HumanML3D (and BVH files as usually exported) are y up, and HumanML3D's canonical
//! motions face +z with the person's left at +x. The project follows ROS REP 103:
//! z up, x forward, y left. Both frames are right-handed, so the change is a proper
//! rotation, a cyclic permutation of the axes:
//!
//! | HumanML3D (y up) | project (z up) |
//! |---|---|
//! | +z (forward) | +x |
//! | +x (left)    | +y |
//! | +y (up)      | +z |
//!
//! Every crossing (importers, exporters, the 263-feature computation, which is defined
//! in HumanML3D's frame) goes through [`humanml3d_to_rep103`] and its inverse
//! [`rep103_to_humanml3d`]; no other code permutes axes.

/// Converts a point or vector from HumanML3D's y-up frame to the project's z-up,
/// x-forward frame (REP 103).
#[inline]
pub fn humanml3d_to_rep103<T: Copy>(v: [T; 3]) -> [T; 3] {
    [v[2], v[0], v[1]]
}

/// Inverse of [`humanml3d_to_rep103`]: project z-up to HumanML3D y-up.
#[inline]
pub fn rep103_to_humanml3d<T: Copy>(v: [T; 3]) -> [T; 3] {
    [v[1], v[2], v[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversion_is_a_proper_rotation_and_inverts() {
        let up_h = [0.0, 1.0, 0.0];
        let fwd_h = [0.0, 0.0, 1.0];
        let left_h = [1.0, 0.0, 0.0];
        assert_eq!(humanml3d_to_rep103(up_h), [0.0, 0.0, 1.0]);
        assert_eq!(humanml3d_to_rep103(fwd_h), [1.0, 0.0, 0.0]);
        assert_eq!(humanml3d_to_rep103(left_h), [0.0, 1.0, 0.0]);
        let v = [0.3, -1.2, 2.5];
        assert_eq!(rep103_to_humanml3d(humanml3d_to_rep103(v)), v);
        // Right-handedness is kept: left × up = forward in both frames.
        let x = nalgebra::Vector3::from(humanml3d_to_rep103(left_h));
        let y = nalgebra::Vector3::from(humanml3d_to_rep103(up_h));
        assert_eq!(
            x.cross(&y),
            nalgebra::Vector3::from(humanml3d_to_rep103(fwd_h))
        );
    }
}
