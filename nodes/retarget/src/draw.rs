//! Human and robot stick figures side by side, for a few frames, as a PNG (no text: the
//! workspace's plotters has no font support). Each panel shows the human (blue, left) and
//! the robot (red, right) in a three-quarter view, feet on a grey floor line; hand and
//! foot targets are small green dots on the robot side.

use std::path::Path;

use human_motion::skeleton::{NUM_JOINTS, PARENTS};
use nalgebra::Vector3;
use plotters::prelude::*;

use crate::error::RetargetError;
use crate::pipeline::Retargeted;

/// Panel size in pixels.
const PANEL: (u32, u32) = (360, 300);
/// Pixels per metre.
const SCALE: f64 = 110.0;

/// Three-quarter projection: x forward, y left, z up → screen (right, down).
fn project(p: Vector3<f64>, origin: (f64, f64), centre: Vector3<f64>) -> (i32, i32) {
    let d = p - Vector3::new(centre.x, centre.y, 0.0);
    let u = 0.55 * d.x - 0.83 * d.y;
    let v = d.z + 0.25 * (0.83 * d.x + 0.55 * d.y) * 0.3;
    ((origin.0 + SCALE * u) as i32, (origin.1 - SCALE * v) as i32)
}

/// Draws `frames` evenly spaced frames of a motion retargeted onto `model` into `path` (PNG).
pub fn draw_frames(
    model: &robot_model::RobotModel,
    out: &Retargeted,
    frames: usize,
    path: &Path,
) -> Result<(), RetargetError> {
    let err = |e: String| RetargetError::Draw {
        path: path.display().to_string(),
        why: e,
    };
    let n = out.states.len();
    let k = frames.clamp(1, n.max(1));
    let picks: Vec<usize> = (0..k)
        .map(|i| if k == 1 { 0 } else { i * (n - 1) / (k - 1) })
        .collect();
    let root = BitMapBackend::new(path, (PANEL.0 * k as u32, PANEL.1)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let human = &out.targets.human_motion;
    let blue = RGBColor(40, 90, 200).stroke_width(3);
    let red = RGBColor(200, 50, 40).stroke_width(3);
    let grey = RGBColor(150, 150, 150).stroke_width(2);
    for (panel, &i) in picks.iter().enumerate() {
        let x0 = (panel as u32 * PANEL.0) as f64;
        let floor = PANEL.1 as f64 - 30.0;
        let draw = |pts: Vec<(i32, i32)>, style: ShapeStyle| {
            root.draw(&PathElement::new(pts, style))
                .map_err(|e| err(e.to_string()))
        };
        draw(
            vec![
                (x0 as i32 + 10, floor as i32),
                ((x0 + PANEL.0 as f64) as i32 - 10, floor as i32),
            ],
            grey,
        )?;
        // Human.
        let hi = ((i as f64 / out.reference.fps) * human.fps as f64).round() as usize;
        let hi = hi.min(human.num_frames() - 1);
        let pelvis = human.joint(hi, 0);
        let ho = (x0 + 0.3 * PANEL.0 as f64, floor);
        for (j, parent) in PARENTS.iter().enumerate().take(NUM_JOINTS) {
            let Some(p) = *parent else { continue };
            draw(
                vec![
                    project(human.joint(hi, p), ho, pelvis),
                    project(human.joint(hi, j), ho, pelvis),
                ],
                blue,
            )?;
        }
        // Robot: every link to its parent link, plus the loop rods.
        let s = &out.states[i];
        let poses = model.forward_kinematics(s);
        let centre = poses[0].translation.vector;
        let ro = (x0 + 0.72 * PANEL.0 as f64, floor);
        for link in model.links().iter().skip(1) {
            let parent = model
                .joint(link.parent_joint.expect("non-root"))
                .parent_link;
            let a = poses[parent].translation.vector;
            let b = poses[link.index].translation.vector;
            draw(vec![project(a, ro, centre), project(b, ro, centre)], red)?;
        }
        for l in model.loops() {
            let a = (poses[l.body_a] * nalgebra::Point3::from(l.point_a)).coords;
            let b = (poses[l.body_b] * nalgebra::Point3::from(l.point_b)).coords;
            draw(
                vec![project(a, ro, centre), project(b, ro, centre)],
                RGBColor(230, 140, 60).stroke_width(1),
            )?;
        }
        for rel in &out.targets.frames[i].ee_rel {
            let (x, y) = project(centre + rel, ro, centre);
            root.draw(&Circle::new((x, y), 3, RGBColor(30, 160, 60).filled()))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
