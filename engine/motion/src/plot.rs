//! Before/after plots of motions as SVG: one panel per channel, time in seconds on the x axis
//! (so motions of different lengths or rates line up), degrees on the y axis.

use std::path::Path;

use plotters::prelude::*;

use crate::Motion;

/// Width of the picture in pixels.
const WIDTH: u32 = 900;
/// Height of one channel's panel in pixels.
const PANEL_HEIGHT: u32 = 170;

/// A plotting failure (the file could not be written, or a named channel does not exist).
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A channel asked for is in neither motion.
    #[error("no channel `{0}` to plot (the motion has: {1})")]
    NoSuchChannel(String, String),
    /// Nothing to plot.
    #[error("the motion has no channels to plot")]
    Empty,
    /// Drawing or writing failed.
    #[error("could not draw {path}: {message}")]
    Draw {
        /// The output file.
        path: String,
        /// Why.
        message: String,
    },
}

/// Draws `after` over `before` (grey), one panel per channel (all, or those named), to an SVG
/// file.
pub fn plot(
    before: &Motion,
    after: &Motion,
    channels: Option<&[String]>,
    path: &Path,
) -> Result<(), PlotError> {
    plot_labelled(before, after, ["before", "after"], channels, path)
}

/// [`plot`] with the caption's names for the two motions (`expected`, `actual` for a golden
/// case).
pub fn plot_labelled(
    before: &Motion,
    after: &Motion,
    [before_label, after_label]: [&str; 2],
    channels: Option<&[String]>,
    path: &Path,
) -> Result<(), PlotError> {
    let names: Vec<String> = match channels {
        Some(names) => {
            for n in names {
                if after.channel(n).is_none() && before.channel(n).is_none() {
                    let have: Vec<&str> = after.channels.iter().map(|c| c.name.as_str()).collect();
                    return Err(PlotError::NoSuchChannel(n.clone(), have.join(", ")));
                }
            }
            names.to_vec()
        }
        None => after.channels.iter().map(|c| c.name.clone()).collect(),
    };
    if names.is_empty() {
        return Err(PlotError::Empty);
    }
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let height = PANEL_HEIGHT * names.len() as u32 + 40;
    let root = SVGBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let (title, body) = root.split_vertically(40);
    let timing = |m: &Motion| match m.durations {
        Some(_) => format!(
            "{} frames, {:.2} s, timed per frame",
            m.frames(),
            m.duration_s()
        ),
        None => format!("{} frames @ {} Hz", m.frames(), m.rate_hz),
    };
    let caption = format!(
        "grey: {before_label} ({})   blue: {after_label} ({})",
        timing(before),
        timing(after)
    );
    title
        .titled(&caption, ("sans-serif", 16))
        .map_err(|e| draw_err(&e))?;
    let duration = before.duration_s().max(after.duration_s()).max(1e-3);
    for (panel, name) in body.split_evenly((names.len(), 1)).iter().zip(&names) {
        // A keyframe motion is drawn at its frames' start times, not at an even rate.
        let series = |m: &Motion| -> Vec<(f64, f64)> {
            m.channel(name)
                .map(|c| {
                    m.start_times()
                        .into_iter()
                        .zip(&c.samples)
                        .map(|(t, &s)| (t, f64::from(s)))
                        .collect()
                })
                .unwrap_or_default()
        };
        let (b, a) = (series(before), series(after));
        let (mut lo, mut hi) = b
            .iter()
            .chain(&a)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, y)| {
                (lo.min(y), hi.max(y))
            });
        if !lo.is_finite() {
            (lo, hi) = (0.0, 180.0);
        }
        let pad = ((hi - lo) * 0.08).max(1.0);
        let mut chart = ChartBuilder::on(panel)
            .caption(name, ("sans-serif", 14))
            .margin(6)
            .x_label_area_size(36)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..duration, (lo - pad)..(hi + pad))
            .map_err(|e| draw_err(&e))?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("degrees")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| draw_err(&e))?;
        chart
            .draw_series(LineSeries::new(b, RGBColor(150, 150, 150).stroke_width(2)))
            .map_err(|e| draw_err(&e))?;
        chart
            .draw_series(LineSeries::new(a, RGBColor(31, 119, 180).stroke_width(2)))
            .map_err(|e| draw_err(&e))?;
    }
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}
