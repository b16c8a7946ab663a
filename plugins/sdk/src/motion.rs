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
}

/// A motion: named channels of joint angles in degrees, all sampled at `rate_hz`.
///
/// Every channel holds the same number of frames; `speed`, when present, holds one RCB-1 speed
/// byte (0 fastest .. 7 slowest) per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Frames per second.
    pub rate_hz: f64,
    /// The joints, in order.
    pub channels: Vec<Channel>,
    /// The optional per-frame RCB-1 speed byte.
    pub speed: Option<Vec<u8>>,
}

impl Motion {
    /// A motion without speed bytes.
    pub fn new(rate_hz: f64, channels: Vec<Channel>) -> Self {
        Motion {
            rate_hz,
            channels,
            speed: None,
        }
    }

    /// The number of frames (that of the first channel; 0 for a motion without channels).
    pub fn frames(&self) -> usize {
        self.channels.first().map_or(0, |c| c.samples.len())
    }

    /// The channel called `name`, if there is one.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The duration in seconds from the first frame to the last.
    pub fn duration_s(&self) -> f64 {
        self.frames().saturating_sub(1) as f64 / self.rate_hz
    }
}
