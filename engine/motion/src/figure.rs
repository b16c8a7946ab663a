//! Stick figures of a robot's poses, from forward kinematics, as SVG: one column per frame, the
//! front view (as you face the robot) above the side view (from the robot's right). The lower
//! foot stays planted where it is at home, so leaning motions lean.

use std::path::Path;

use plotters::prelude::*;

use crate::Motion;
use crate::plot::PlotError;
use crate::robot::RobotProfile;
use crate::robot::body::Figure;
use crate::robot::kinematics::LimbPose;

/// One panel's size in pixels.
const PANEL: (u32, u32) = (280, 300);
/// The servo angles of every slot at `frame`: the motion's channels where it has the joint,
/// home elsewhere.
pub fn slots_at(motion: &Motion, robot: &RobotProfile, frame: usize) -> Vec<f32> {
    let mut slots = robot.home.clone();
    for channel in &motion.channels {
        if let Some(joint) = robot.joint(&channel.name) {
            slots[joint.slot] = channel.samples[frame];
        }
    }
    slots
}

/// Evenly spaced frames (at most `n`, first and last included) of a motion of `frames` frames.
pub fn spread(frames: usize, n: usize) -> Vec<usize> {
    match (frames, n) {
        (0, _) | (_, 0) => vec![],
        (f, n) if f <= n => (0..f).collect(),
        (f, 1) => vec![f / 2],
        (f, n) => (0..n).map(|i| i * (f - 1) / (n - 1)).collect(),
    }
}

/// Draws `robot` in the poses of `frames` of `motion` to an SVG file, under `title` (what the
/// motion is: its file, chain or turn; none when empty).
pub fn figure(
    motion: &Motion,
    robot: &RobotProfile,
    frames: &[usize],
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let Some(body) = robot.figure() else {
        return Err(draw_err(&format!(
            "the {} has no figure ([kinematics] in a profile, [figure] in a robot file)",
            robot.name
        )));
    };
    if frames.is_empty() {
        return Err(PlotError::Empty);
    }
    if let Some(&f) = frames.iter().find(|&&f| f >= motion.frames()) {
        return Err(draw_err(&format!(
            "frame {f} is past the motion's last frame {}",
            motion.frames().saturating_sub(1)
        )));
    }
    let home_pose = body.pose(&robot.home, robot).map_err(|e| draw_err(&e))?;
    let (extent, floor) = body.view(&home_pose);
    let mut poses = Vec::new();
    for &f in frames {
        let slots = slots_at(motion, robot, f);
        let pose = body.pose(&slots, robot).map_err(|e| draw_err(&e))?;
        poses.push((f, body.planted(&pose, &home_pose)));
    }
    let heading = if title.is_empty() { 0 } else { 30 };
    let size = (PANEL.0 * frames.len() as u32, PANEL.1 * 2 + heading);
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let (top, panels) = root.split_vertically(heading);
    if !title.is_empty() {
        top.titled(title, ("sans-serif", 14))
            .map_err(|e| draw_err(&e))?;
    }
    let columns = panels.split_evenly((2, frames.len()));
    // A keyframe motion's frames start at their own times, not at an even rate.
    let starts = motion.start_times();
    for (i, (f, pose)) in poses.iter().enumerate() {
        let t = starts[*f];
        for (row, view) in [(0, View::Front), (1, View::Side)] {
            let area = &columns[row * frames.len() + i];
            let caption = format!("frame {f} ({t:.2} s), {}", view.name());
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 14))
                .margin(6)
                .build_cartesian_2d(-extent..extent, -extent..extent)
                .map_err(|e| draw_err(&e))?;
            // The floor under the home pose's soles.
            chart
                .draw_series(LineSeries::new(
                    [(-extent * 0.7, floor), (extent * 0.7, floor)],
                    RGBColor(200, 200, 200),
                ))
                .map_err(|e| draw_err(&e))?;
            draw_pose(&mut chart, pose, &body, view).map_err(|e| draw_err(&e))?;
        }
    }
    root.present().map_err(|e| draw_err(&e))
}

#[derive(Clone, Copy)]
enum View {
    /// Facing the robot: its left is on the right of the picture.
    Front,
    /// From the robot's right: forward is to the right.
    Side,
}

impl View {
    fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Side => "side",
        }
    }

    fn project(self, p: &nalgebra::Point3<f64>) -> (f64, f64) {
        match self {
            View::Front => (p.y, p.z),
            View::Side => (p.x, p.z),
        }
    }
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_pose(
    chart: &mut Chart<'_, '_>,
    pose: &[LimbPose],
    body: &Figure<'_>,
    view: View,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let style = |name: &str| {
        let colour = if name.starts_with("left") || name.starts_with("l_") {
            RGBColor(30, 90, 200)
        } else if name.starts_with("right") || name.starts_with("r_") {
            RGBColor(200, 60, 40)
        } else {
            RGBColor(40, 40, 40)
        };
        colour.stroke_width(3)
    };
    // The torso: the outline through the listed limbs' origins.
    let mut outline: Vec<(f64, f64)> = body
        .torso()
        .iter()
        .filter_map(|n| pose.iter().find(|l| &l.name == n))
        .map(|l| view.project(&l.points[0]))
        .collect();
    if let Some(&first) = outline.first() {
        outline.push(first);
        chart
            .draw_series(LineSeries::new(
                outline,
                RGBColor(90, 90, 90).stroke_width(2),
            ))
            .map_err(|e| err(&e))?;
    }
    for limb in pose {
        let points: Vec<(f64, f64)> = limb.points.iter().map(|p| view.project(p)).collect();
        if limb.name == "head" {
            let (cx, cy) = points[0];
            let ring: Vec<(f64, f64)> = (0..=36)
                .map(|i| {
                    let a = f64::from(i) * std::f64::consts::TAU / 36.0;
                    (
                        cx + body.head_radius() * a.cos(),
                        cy + body.head_radius() * a.sin(),
                    )
                })
                .collect();
            chart
                .draw_series(LineSeries::new(ring, RGBColor(40, 40, 40).stroke_width(2)))
                .map_err(|e| err(&e))?;
        }
        chart
            .draw_series(LineSeries::new(points.clone(), style(&limb.name)))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, 3, style(&limb.name).filled())),
            )
            .map_err(|e| err(&e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_picks_first_and_last() {
        assert_eq!(spread(100, 5), [0, 24, 49, 74, 99]);
        assert_eq!(spread(3, 5), [0, 1, 2]);
        assert_eq!(spread(0, 5), Vec::<usize>::new());
        assert_eq!(spread(9, 1), [4]);
    }
}
