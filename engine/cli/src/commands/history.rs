//! `adverb history`: the remembered conversations, turn by turn with the robot's state, and a
//! chart of intensity (coloured by emotion) and heartbeat over the turns.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use plotters::prelude::*;

use adverb_cognition::{Memory, PastTurn, Rules, default_data_dir, palette};

/// The `history` command's arguments.
#[derive(Args)]
pub struct HistoryArgs {
    /// Only this person's conversations [default: everyone's].
    #[arg(long, value_name = "NAME")]
    pub person: Option<String>,
    /// The person memory folder (its `memory.sqlite`) [default: as `chat` uses it].
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Also draw intensity per emotion and the heartbeat over the turns, to this SVG file.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// The rules whose emotion colours the chart uses (a bundled name or a file).
    #[arg(long, value_name = "FILE", default_value = "default")]
    pub rules: String,
    /// The chart's time axis: one step a turn, or the seconds between turns (a long silence
    /// shows, and the rules' decay per second with it).
    #[arg(long, value_enum, default_value_t = Axis::Turns)]
    pub by: Axis,
}

/// What the chart's x axis counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Axis {
    /// Turn numbers.
    Turns,
    /// Seconds from the first turn shown.
    Seconds,
}

/// Runs `adverb history`.
pub fn history(args: &HistoryArgs) -> Result<()> {
    let data = args.data.clone().unwrap_or_else(default_data_dir);
    let file = data.join("memory.sqlite");
    if !file.exists() {
        bail!(
            "no person memory at {} (chat writes it; --data DIR for another)",
            file.display()
        );
    }
    let memory = Memory::open(&file)?;
    let turns = memory.history(args.person.as_deref())?;
    if turns.is_empty() {
        match &args.person {
            Some(p) => bail!("{}: no turns with `{p}`", file.display()),
            None => bail!("{}: no turns remembered yet", file.display()),
        }
    }
    print!("{}", text(&turns));
    if let Some(out) = &args.output {
        let rules = Rules::resolve(&args.rules)?;
        chart(&turns, &rules, args.by, out).with_context(|| out.display().to_string())?;
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The conversations as text: a heading per interaction, then each turn's words and state.
fn text(turns: &[PastTurn]) -> String {
    let mut out = String::new();
    let mut current = None;
    let mut start = 0.0;
    for t in turns {
        if current != Some(t.interaction) {
            current = Some(t.interaction);
            start = t.at;
            out.push_str(&format!(
                "{} · interaction {} · started {}\n",
                t.person,
                t.interaction,
                utc(t.at)
            ));
        }
        let input = t.input.as_deref().unwrap_or("(a face appeared)");
        out.push_str(&format!(
            "  {:>3}  +{:>6.1} s  > {input}\n",
            t.n,
            t.at - start
        ));
        if let Some(reply) = &t.reply {
            out.push_str(&format!("                   {reply}\n"));
        }
        out.push_str(&format!("                   [{}]\n", state(t)));
    }
    out
}

/// A turn's state as the chat's state line shows it.
fn state(t: &PastTurn) -> String {
    let Some(s) = &t.state else {
        return "state not recorded (a turn from before adverb kept it)".into();
    };
    let mut line = format!(
        "{} {} ({}) · {} · {:.0} bpm",
        s.mood.emotion,
        s.mood.intensity,
        t.region.as_deref().unwrap_or("?"),
        s.physical,
        t.bpm.unwrap_or(f64::NAN)
    );
    match (&t.motion, &t.chain) {
        (Some(m), Some(c)) if !c.is_empty() => line.push_str(&format!(" · {m} · {c}")),
        (Some(m), _) => line.push_str(&format!(" · {m}")),
        _ => line.push_str(" · no motion"),
    }
    line
}

/// Seconds since the epoch as `2026-12-17 23:55:01 UTC`.
fn utc(at: f64) -> String {
    adverb_dialogue::UtcTime::at(at.floor() as i64).to_string()
}

/// The colour `rules` give emotion `name` (the one palette for a name they do not declare).
fn colour(rules: &Rules, name: &str) -> RGBColor {
    let (r, g, b) = palette::rgb(&rules.colour_of(name));
    RGBColor(r, g, b)
}

/// Two panels over the turns (numbered across all interactions, or in seconds): the intensity,
/// each segment in its emotion's colour with a legend, and the heartbeat.
fn chart(turns: &[PastTurn], rules: &Rules, by: Axis, path: &Path) -> Result<()> {
    // Where each turn lies on the x axis: from its start to the next turn's, and its mark.
    let t0 = turns[0].at;
    let spans: Vec<(f64, f64)> = (0..turns.len())
        .map(|i| match by {
            Axis::Turns => (i as f64 + 0.5, i as f64 + 1.5),
            Axis::Seconds => {
                let start = turns[i].at - t0;
                let end = turns.get(i + 1).map_or(start + 1.0, |n| n.at - t0);
                (start, end.max(start))
            }
        })
        .collect();
    let mark = |i: usize| match by {
        Axis::Turns => i as f64 + 1.0,
        Axis::Seconds => spans[i].0,
    };
    let known: Vec<(usize, &PastTurn)> = turns
        .iter()
        .enumerate()
        .filter(|(_, t)| t.state.is_some())
        .collect();
    if known.is_empty() {
        bail!("none of these turns has its state recorded: nothing to draw");
    }
    let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("could not draw: {e}");
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (top, bottom) = root.split_vertically(300);
    let (left, right) = (spans[0].0, spans[spans.len() - 1].1.max(spans[0].0 + 1.0));
    // Room on the right for the legend, past the last point, so it covers none.
    let x_range = left..right + (right - left) * 0.2;
    let who = match turns.iter().all(|t| t.person == turns[0].person) {
        true => turns[0].person.clone(),
        false => "everyone".into(),
    };
    let mut intensity = ChartBuilder::on(&top)
        .caption(
            format!("{who}: intensity by emotion over {} turns", turns.len()),
            ("sans-serif", 16),
        )
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(45)
        .build_cartesian_2d(x_range.clone(), 0.0..1.05)
        .map_err(|e| err(&e))?;
    let x_label = |x: &f64| format!("{x:.0}");
    let x_desc = match by {
        Axis::Turns => "turn",
        Axis::Seconds => "seconds",
    };
    let ticks = match by {
        Axis::Turns => turns.len().clamp(2, 20),
        Axis::Seconds => 12,
    };
    intensity
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("intensity")
        .x_labels(ticks)
        .x_label_formatter(&x_label)
        .disable_x_mesh()
        .draw()
        .map_err(|e| err(&e))?;
    // Where each interaction starts: a grey line and its number.
    for (i, t) in turns.iter().enumerate() {
        if i == 0 || turns[i - 1].interaction != t.interaction {
            let x = spans[i].0;
            intensity
                .draw_series(LineSeries::new(
                    [(x, 0.0), (x, 1.05)],
                    RGBColor(170, 170, 170),
                ))
                .map_err(|e| err(&e))?;
            intensity
                .draw_series([Text::new(
                    format!(" interaction {}", t.interaction),
                    (x, 1.03),
                    ("sans-serif", 12),
                )])
                .map_err(|e| err(&e))?;
        }
    }
    let mut seen: Vec<&str> = Vec::new();
    for (i, t) in &known {
        let s = t.state.as_ref().expect("filtered");
        let c = colour(rules, &s.mood.emotion);
        let ((a, b), x) = (spans[*i], mark(*i));
        let y = s.mood.intensity;
        // A step from the turn before (its height) to this one, in this turn's colour.
        let prev = known
            .iter()
            .rev()
            .find(|(j, _)| j < i)
            .and_then(|(_, p)| p.state.as_ref())
            .map(|p| p.mood.intensity);
        let mut points = vec![(a, prev.unwrap_or(y)), (a, y), (b, y)];
        if prev.is_none() {
            points.remove(0);
        }
        let series = intensity
            .draw_series(LineSeries::new(points, c.stroke_width(3)))
            .map_err(|e| err(&e))?;
        if !seen.contains(&s.mood.emotion.as_str()) {
            seen.push(&s.mood.emotion);
            series
                .label(s.mood.emotion.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c.stroke_width(3)));
        }
        intensity
            .draw_series([Circle::new((x, y), 3, c.filled())])
            .map_err(|e| err(&e))?;
    }
    intensity
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(&e))?;
    let bpm: Vec<(f64, f64)> = known
        .iter()
        .filter_map(|(i, t)| t.bpm.map(|b| (mark(*i), b)))
        .collect();
    let (lo, hi) = bpm
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, b)| {
            (lo.min(b), hi.max(b))
        });
    let (lo, hi) = if lo.is_finite() {
        (lo - 5.0, hi + 5.0)
    } else {
        (60.0, 140.0)
    };
    let mut heart = ChartBuilder::on(&bottom)
        .caption("heartbeat", ("sans-serif", 14))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(45)
        .build_cartesian_2d(x_range, lo..hi)
        .map_err(|e| err(&e))?;
    heart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("bpm")
        .x_labels(ticks)
        .x_label_formatter(&x_label)
        .disable_x_mesh()
        .draw()
        .map_err(|e| err(&e))?;
    heart
        .draw_series(LineSeries::new(bpm.clone(), RED.stroke_width(2)))
        .map_err(|e| err(&e))?;
    heart
        .draw_series(bpm.iter().map(|&p| Circle::new(p, 3, RED.filled())))
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates() {
        // Checked against `date -u -d @…`.
        assert_eq!(utc(0.0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc(951_782_400.0), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc(1_797_551_701.5), "2026-12-17 23:55:01 UTC");
        // A Thursday (`date -u -d @1797551701 +%u` says 4, Monday 1).
        assert_eq!(adverb_dialogue::UtcTime::at(1_797_551_701).weekday, 3);
    }
}
