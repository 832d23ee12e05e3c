//! An animated GIF of a skill on the simulated Digit: side and front views of the robot
//! (stick figure from forward kinematics: every link to its parent, the closed-loop rods)
//! with its reference ghosted behind it, the ground with a scale in metres, and the time.
//! Rollouts ([`crate::eval`], the policy runner's local run) offer their states as they
//! go; the frames are drawn when the file is written.

use std::path::Path;

use figures::ink::{GHOST, GROUND, ROBOT, ROD};
use figures::plotters::prelude::*;
use figures::{Area, DrawResult, GifWriter, HPos, LegendEntry, VPos, header, height_ruler, text};
use nalgebra::Vector3;
use robot_model::{KinematicState, RobotModel};
use serde::{Deserialize, Serialize};

use crate::error::{Result, TrainError};

/// Frames per second: every fourth 50 Hz control step; 10 s stay under 1 MB.
pub const FPS: f64 = 12.5;
/// Width and height (pixels): two 320-pixel views under the header.
pub const SIZE: (u32, u32) = (640, 360);
/// Pixels per metre: 2 m above the floor fit (a hand raised high).
const SCALE: f64 = 130.0;
/// Floor line, pixels above the bottom of a view.
const FLOOR_PX: i32 = 36;
/// Share of the way the camera moves towards the robot each frame (a steady view that
/// follows a walk).
const FOLLOW: f64 = 0.15;

/// What an animation file holds (`wia run --json`, `wia eval --json`, `summary.json`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct AnimationReport {
    /// The GIF written.
    pub path: String,
    /// Frames.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    /// Seconds of simulated time shown.
    pub seconds: f64,
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// File size (bytes).
    pub bytes: u64,
}

/// One frame: the time, the robot and the reference frame it tracks.
#[derive(Clone, Debug)]
struct Frame {
    t: f64,
    robot: KinematicState,
    reference: Option<KinematicState>,
}

/// The frames of an animation, collected during a rollout.
#[derive(Clone, Debug)]
pub struct SkillAnimation {
    title: String,
    frames: Vec<Frame>,
}

impl SkillAnimation {
    /// An empty animation whose header reads `title` (the skill, and where it ran).
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            frames: Vec::new(),
        }
    }

    /// Offers the state at time `t` (s, from the rollout's start) and the reference frame
    /// it tracks; kept when the next frame at [`FPS`] is due.
    pub fn offer(&mut self, t: f64, robot: &KinematicState, reference: Option<&KinematicState>) {
        if t + 1e-9 >= self.frames.len() as f64 / FPS {
            self.frames.push(Frame {
                t,
                robot: robot.clone(),
                reference: reference.cloned(),
            });
        }
    }

    /// Frames collected.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True before the first frame.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Draws the frames of `model` into `path` (GIF, written atomically).
    pub fn write(&self, model: &RobotModel, path: &Path) -> Result<AnimationReport> {
        let err = |why: String| TrainError::Io {
            path: path.display().to_string(),
            why,
        };
        if self.frames.is_empty() {
            return Err(err("no frames to animate: the rollout did not run".into()));
        }
        let inks = [BLACK, ROBOT, ROD, GHOST, GROUND];
        let mut gif = GifWriter::create(path, SIZE, FPS, &inks).map_err(|e| err(e.why))?;
        let start = self.frames[0].robot.root_pose.translation.vector;
        let mut camera = (start.x, start.y);
        for f in &self.frames {
            let root = f.robot.root_pose.translation.vector;
            camera.0 += FOLLOW * (root.x - camera.0);
            camera.1 += FOLLOW * (root.y - camera.1);
            gif.draw_frame(|area| self.draw_frame(model, f, camera, area))
                .map_err(|e| err(e.why))?;
        }
        let s = gif.finish().map_err(|e| err(e.why))?;
        Ok(AnimationReport {
            path: path.display().to_string(),
            frames: s.frames,
            fps: s.fps,
            seconds: self.frames.len() as f64 / s.fps,
            width: s.size.0,
            height: s.size.1,
            bytes: s.bytes,
        })
    }

    /// Header with the time, then the side view (looking at the robot's right side, x
    /// forward to the right) and the front view (facing it, its left to the right).
    fn draw_frame(
        &self,
        model: &RobotModel,
        f: &Frame,
        camera: (f64, f64),
        area: &Area<'_>,
    ) -> DrawResult {
        let body = header(
            area,
            &self.title,
            &[
                LegendEntry::line("simulated Digit", ROBOT),
                LegendEntry::line("reference motion", GHOST),
            ],
        )?;
        text(18.0, BLACK).anchor(HPos::Right, VPos::Top).draw(
            area,
            &format!("t = {:.2} s", f.t),
            (SIZE.0 as i32 - 16, 34),
        )?;
        let (side, front) = body.split_horizontally(SIZE.0 / 2);
        let robot = model.stick_figure(&model.forward_kinematics(&f.robot));
        let reference = f
            .reference
            .as_ref()
            .map(|r| model.stick_figure(&model.forward_kinematics(r)));
        let views = [
            (&side, View::Side, camera.0),
            (&front, View::Front, camera.1),
        ];
        for (panel, view, centre) in views {
            let v = Projection::new(panel, view, centre);
            v.ground(panel)?;
            if let Some(r) = &reference {
                v.segments(panel, &r.links, GHOST.stroke_width(6))?;
            }
            v.segments(panel, &robot.links, ROBOT.stroke_width(3))?;
            v.segments(panel, &robot.rods, ROD.stroke_width(1))?;
        }
        Ok(())
    }
}

/// Which way a view looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum View {
    /// From the robot's right: x to the right, z up.
    Side,
    /// From the front: y (the robot's left) to the right, z up.
    Front,
}

/// A view's mapping from world metres to the pixels of its panel.
struct Projection {
    view: View,
    /// World coordinate (x or y) at the panel's centre.
    centre: f64,
    width: i32,
    floor: i32,
}

impl Projection {
    fn new(panel: &Area<'_>, view: View, centre: f64) -> Self {
        let (w, h) = panel.dim_in_pixel();
        Self {
            view,
            centre,
            width: w as i32,
            floor: h as i32 - FLOOR_PX,
        }
    }

    fn across(&self, p: &Vector3<f64>) -> f64 {
        match self.view {
            View::Side => p.x,
            View::Front => p.y,
        }
    }

    fn px(&self, along: f64) -> i32 {
        self.width / 2 + ((along - self.centre) * SCALE).round() as i32
    }

    fn point(&self, p: &Vector3<f64>) -> (i32, i32) {
        (
            self.px(self.across(p)),
            self.floor - (p.z * SCALE).round() as i32,
        )
    }

    /// Draws segments whose ends are both inside the panel (the other view is beside it).
    fn segments(
        &self,
        panel: &Area<'_>,
        segs: &[[Vector3<f64>; 2]],
        style: ShapeStyle,
    ) -> DrawResult {
        let inside = |(x, _): (i32, i32)| (0..self.width).contains(&x);
        for [a, b] in segs {
            let (a, b) = (self.point(a), self.point(b));
            if inside(a) && inside(b) {
                panel.draw(&PathElement::new(vec![a, b], style))?;
            }
        }
        Ok(())
    }

    /// The view's name, the height scale, the ground line with a tick every 0.25 m and a
    /// label every 0.5 m (world coordinates, so travel shows as the ticks pass).
    fn ground(&self, panel: &Area<'_>) -> DrawResult {
        let (name, axis) = match self.view {
            View::Side => ("side view", "x (m)"),
            View::Front => ("front view", "y (m)"),
        };
        text(14.0, BLACK).draw(panel, name, (8, 4))?;
        height_ruler(panel, 44, self.floor, SCALE, 1.75)?;
        panel.draw(&PathElement::new(
            vec![(48, self.floor), (self.width - 6, self.floor)],
            GROUND.stroke_width(2),
        ))?;
        let half = self.width as f64 / 2.0 / SCALE;
        let first = ((self.centre - half) / 0.25).ceil() as i64;
        let last = ((self.centre + half) / 0.25).floor() as i64;
        for k in first..=last {
            let x = self.px(k as f64 * 0.25);
            if !(52..self.width - 52).contains(&x) {
                continue;
            }
            let tick = if k % 2 == 0 { 7 } else { 4 };
            panel.draw(&PathElement::new(
                vec![(x, self.floor), (x, self.floor + tick)],
                GROUND.stroke_width(1),
            ))?;
            if k % 2 == 0 {
                text(12.0, BLACK).anchor(HPos::Center, VPos::Top).draw(
                    panel,
                    &format!("{}", k as f64 * 0.25),
                    (x, self.floor + 9),
                )?;
            }
        }
        text(12.0, BLACK).draw(panel, axis, (self.width - 36, self.floor + 9))
    }
}
