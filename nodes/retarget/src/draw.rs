//! Human and robot stick figures side by side, for a few frames, as a PNG: a title naming
//! the motion, a legend, a height scale in metres and each panel's time. Each panel shows
//! the human (blue, left) and the robot (red, right) in a three-quarter view, feet on a
//! grey floor line; hand and foot targets are small green dots on the robot side.

use std::path::Path;

use figures::ink::{GROUND, HUMAN, ROBOT, ROD, TARGET};
use figures::plotters::prelude::*;
use figures::{Area, DrawResult, LegendEntry, Mark, RULER_PX, header, height_ruler, text};
use human_motion::skeleton::{NUM_JOINTS, PARENTS};
use nalgebra::Vector3;

use crate::error::RetargetError;
use crate::pipeline::Retargeted;

/// Panel size in pixels.
const PANEL: (u32, u32) = (360, 300);
/// Pixels per metre.
const SCALE: f64 = 110.0;
/// Floor line, pixels above a panel's bottom.
const FLOOR_PX: f64 = 30.0;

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
    let n = out.states.len();
    let k = frames.clamp(1, n.max(1));
    let picks: Vec<usize> = (0..k)
        .map(|i| if k == 1 { 0 } else { i * (n - 1) / (k - 1) })
        .collect();
    let size = (
        RULER_PX as u32 + PANEL.0 * k as u32,
        figures::HEADER_PX + PANEL.1,
    );
    let title = format!(
        "{}: human motion (left) retargeted onto Digit (right)",
        out.reference.prompt.as_deref().unwrap_or("motion")
    );
    figures::save_png(path, size, |root| {
        let body = header(
            root,
            &title,
            &[
                LegendEntry::line("human", HUMAN),
                LegendEntry::line("Digit", ROBOT),
                LegendEntry {
                    label: "closed-loop rods".into(),
                    color: ROD,
                    mark: Mark::Line(1),
                },
                LegendEntry::dot("hand and foot targets", TARGET),
            ],
        )?;
        let floor = PANEL.1 as f64 - FLOOR_PX;
        height_ruler(&body, RULER_PX - 10, floor as i32, SCALE, 1.5)?;
        for (panel, &i) in picks.iter().enumerate() {
            let x0 = (RULER_PX as u32 + panel as u32 * PANEL.0) as f64;
            draw_panel(model, out, i, &body, x0)?;
        }
        Ok(())
    })
    .map_err(|e| RetargetError::Draw {
        path: path.display().to_string(),
        why: e.why,
    })
}

/// One panel at `x0`: frame `i`'s time, floor, human and robot.
fn draw_panel(
    model: &robot_model::RobotModel,
    out: &Retargeted,
    i: usize,
    area: &Area<'_>,
    x0: f64,
) -> DrawResult {
    let floor = PANEL.1 as f64 - FLOOR_PX;
    let draw = |pts: Vec<(i32, i32)>, style: ShapeStyle| -> DrawResult {
        Ok(area.draw(&PathElement::new(pts, style))?)
    };
    text(14.0, BLACK).draw(
        area,
        &format!("t = {:.2} s", i as f64 / out.reference.fps),
        (x0 as i32 + 10, 4),
    )?;
    draw(
        vec![
            (x0 as i32 + 10, floor as i32),
            ((x0 + PANEL.0 as f64) as i32 - 10, floor as i32),
        ],
        GROUND.stroke_width(2),
    )?;
    // Human.
    let human = &out.targets.human_motion;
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
            HUMAN.stroke_width(3),
        )?;
    }
    // Robot: every link to its parent link, plus the loop rods.
    let poses = model.forward_kinematics(&out.states[i]);
    let centre = poses[0].translation.vector;
    let ro = (x0 + 0.72 * PANEL.0 as f64, floor);
    let fig = model.stick_figure(&poses);
    for [a, b] in &fig.links {
        draw(
            vec![project(*a, ro, centre), project(*b, ro, centre)],
            ROBOT.stroke_width(3),
        )?;
    }
    for [a, b] in &fig.rods {
        draw(
            vec![project(*a, ro, centre), project(*b, ro, centre)],
            ROD.stroke_width(1),
        )?;
    }
    for rel in &out.targets.frames[i].ee_rel {
        let (x, y) = project(centre + rel, ro, centre);
        area.draw(&Circle::new((x, y), 3, TARGET.filled()))?;
    }
    Ok(())
}
