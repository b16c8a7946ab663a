//! The motion model: named joint signals at one frame rate.

/// One joint's signal: its name and one angle (degrees) per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The joint's name, e.g. `right_elbow` or `Hips.Xrotation`.
    pub name: String,
    /// One sample per frame, in degrees.
    pub samples: Vec<f32>,
}

impl Channel {
    /// A channel named `name` with the given samples.
    pub fn new(name: impl Into<String>, samples: Vec<f32>) -> Self {
        Channel {
            name: name.into(),
            samples,
        }
    }

    /// The smallest and the largest sample: [`extent`] of its samples.
    pub fn extent(&self) -> (f32, f32) {
        extent(&self.samples)
    }
}

/// The smallest and the largest of `samples`, `(min, max)`; NaN is passed over, and no samples
/// give `(inf, -inf)`. Vectorised, for a signal of any length.
pub fn extent(samples: &[f32]) -> (f32, f32) {
    // Compares, not `f32::min`/`max`: those have IEEE minNum semantics, which WebAssembly's
    // `f32.min` lacks, so on wasm32 they become a call to a libm function per sample. A compare
    // chain cannot be reordered into a vector reduction, so it runs in LANES independent lanes
    // (3x faster natively than one chain), folded at the end.
    const LANES: usize = 16;
    let lower = |a: f32, s: f32| if s < a { s } else { a };
    let higher = |a: f32, s: f32| if s > a { s } else { a };
    let (mut lo, mut hi) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
    let blocks = samples.chunks_exact(LANES);
    let rest = blocks.remainder();
    for block in blocks {
        for k in 0..LANES {
            lo[k] = lower(lo[k], block[k]);
            hi[k] = higher(hi[k], block[k]);
        }
    }
    (
        lo.iter()
            .chain(rest)
            .fold(f32::INFINITY, |a, &s| lower(a, s)),
        hi.iter()
            .chain(rest)
            .fold(f32::NEG_INFINITY, |a, &s| higher(a, s)),
    )
}

/// A motion: named channels of joint angles in degrees, one sample per frame.
///
/// Every channel holds the same number of frames; `speed`, when present, holds one RCB-1 speed
/// byte (0 fastest .. 7 slowest) per frame. Frames are evenly spaced at `rate_hz` unless the
/// motion carries `durations`: keyframe motions (Kondo files) do, because on the RCB-1 each
/// keyframe takes as long as its servos need, and an effect must see where the keyframes are in
/// time.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Frames per second.
    pub rate_hz: f64,
    /// The joints, in order.
    pub channels: Vec<Channel>,
    /// The optional per-frame RCB-1 speed byte.
    pub speed: Option<Vec<u8>>,
    /// How long each frame lasts, in seconds: from when it is sent to when the next one is (the
    /// servos reach it within that time). `None`: every frame lasts `1 / rate_hz`. An effect
    /// that makes or drops frames gives each new frame the duration of the frame it comes from
    /// ([`FrameReader`](crate::FrameReader) does this), so a slow keyframe stays slow.
    pub durations: Option<Vec<f32>>,
}

impl Motion {
    /// An evenly timed motion without speed bytes.
    pub fn new(rate_hz: f64, channels: Vec<Channel>) -> Self {
        Motion {
            rate_hz,
            channels,
            speed: None,
            durations: None,
        }
    }

    /// The number of frames (that of the first channel; 0 for a motion without channels).
    pub fn frames(&self) -> usize {
        self.channels.first().map_or(0, |c| c.samples.len())
    }

    /// Which channels a comma-separated list of names picks (a `text` parameter such as
    /// `channels = "right_elbow, neck"`), one flag per channel; an empty list picks all. A name
    /// the motion does not have is an error that lists the motion's channels and, for a near
    /// miss, says which one was meant.
    pub fn pick(&self, names: &str) -> Result<Vec<bool>, String> {
        let names: Vec<&str> = names
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        if let Some(missing) = names.iter().find(|n| self.channel(n).is_none()) {
            let known: Vec<&str> = self.channels.iter().map(|c| c.name.as_str()).collect();
            let near = known
                .iter()
                .map(|k| (edits(missing, k), k))
                .filter(|(d, k)| *d <= 2.max(k.len() / 4))
                .min();
            let meant = near.map_or(String::new(), |(_, k)| format!("; did you mean `{k}`?"));
            return Err(format!(
                "no channel `{missing}` in the motion (it has: {}){meant}",
                known.join(", ")
            ));
        }
        Ok(self
            .channels
            .iter()
            .map(|c| names.is_empty() || names.contains(&c.name.as_str()))
            .collect())
    }

    /// The channel called `name`, if there is one.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// How long frame `frame` lasts, in seconds (its duration, or `1 / rate_hz`).
    pub fn frame_s(&self, frame: usize) -> f64 {
        match &self.durations {
            Some(d) => f64::from(d[frame]),
            None => 1.0 / self.rate_hz,
        }
    }

    /// When each frame starts, in seconds from the first.
    pub fn start_times(&self) -> Vec<f64> {
        let mut t = 0.0;
        (0..self.frames())
            .map(|i| {
                let start = t;
                t += self.frame_s(i);
                start
            })
            .collect()
    }

    /// The time in seconds from the first frame's start to the last frame's start.
    pub fn duration_s(&self) -> f64 {
        let frames = self.frames();
        match &self.durations {
            Some(d) => d[..frames.saturating_sub(1)]
                .iter()
                .map(|&x| f64::from(x))
                .sum(),
            None => frames.saturating_sub(1) as f64 / self.rate_hz,
        }
    }
}

/// How many single-character insertions, deletions and substitutions turn `a` into `b`
/// (Levenshtein), for "did you mean".
fn edits(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::extent;

    #[test]
    fn extent_is_the_min_and_max_wherever_they_fall() {
        assert_eq!(extent(&[]), (f32::INFINITY, f32::NEG_INFINITY));
        assert_eq!(extent(&[3.0]), (3.0, 3.0));
        assert_eq!(extent(&[f32::NAN, 2.0, f32::NAN, -1.0]), (-1.0, 2.0));
        // Every length around the lane width, with the extremes in the lanes and in the rest.
        for n in 2..40 {
            for at in 0..n {
                let mut s: Vec<f32> = (0..n).map(|i| (i % 5) as f32).collect();
                s[at] = -7.0;
                s[(at + 1) % n] = 9.0;
                assert_eq!(extent(&s), (-7.0, 9.0), "{n} samples, -7 at {at}");
            }
        }
    }
}
