//! Reading a motion at fractional frame positions: how time-domain effects (resample, timewarp)
//! move through a motion.

use crate::Motion;

/// Positions closer than this to a whole frame read that frame alone, so that decimal steps
/// (0.3 x 10 = 3.0000000000000004) land where a person expects.
pub const SNAP: f64 = 1e-9;

/// Where each output frame reads the input: the two frames around its position and the weight of
/// the second. Computed once and shared by every channel, so the per-sample work is one
/// multiply-add without branches.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameReader {
    taps: Vec<(u32, u32, f32)>,
    /// The input's frame count: every tap index is below it.
    frames: usize,
}

impl FrameReader {
    /// A reader for input positions `positions` (frames, each in `0..=frames-1`) of a motion with
    /// `frames` frames. A motion without frames has no position to read: its reader reads nothing.
    pub fn new(positions: &[f64], frames: usize) -> Self {
        if frames == 0 {
            return FrameReader {
                taps: Vec::new(),
                frames,
            };
        }
        let last = frames - 1;
        let taps = positions
            .iter()
            .map(|&x| {
                let x = x.clamp(0.0, last as f64);
                let nearest = (x + 0.5) as usize; // x >= 0: round half up without libm
                if (x - nearest as f64).abs() <= SNAP {
                    return (nearest as u32, nearest as u32, 0.0);
                }
                let i = x as usize; // x >= 0: truncation is floor
                (i as u32, (i + 1).min(last) as u32, (x - i as f64) as f32)
            })
            .collect();
        FrameReader { taps, frames }
    }

    /// One channel read at the positions, linearly interpolated.
    ///
    /// Panics if `samples` does not have the `frames` samples the reader was made for.
    #[inline]
    pub fn read(&self, samples: &[f32]) -> Vec<f32> {
        assert_eq!(
            samples.len(),
            self.frames,
            "a channel of the motion it was made for"
        );
        let lerp = |&(i0, i1, w): &(u32, u32, f32)| {
            // SAFETY: `new` clamps every index to `frames - 1`, and `samples` has `frames`
            // samples (asserted above). Unchecked, the loop has no branch per sample.
            let (a, b) = unsafe {
                (
                    *samples.get_unchecked(i0 as usize),
                    *samples.get_unchecked(i1 as usize),
                )
            };
            a + w * (b - a)
        };
        // Blocks of `BLOCK` taps: WebAssembly fuel is charged per loop iteration, so an
        // unrolled block costs one charge instead of `BLOCK`.
        const BLOCK: usize = 8;
        let mut out = vec![0.0; self.taps.len()];
        let mut outs = out.chunks_exact_mut(BLOCK);
        let mut taps = self.taps.chunks_exact(BLOCK);
        for (o, t) in (&mut outs).zip(&mut taps) {
            for k in 0..BLOCK {
                o[k] = lerp(&t[k]);
            }
        }
        for (o, t) in outs.into_remainder().iter_mut().zip(taps.remainder()) {
            *o = lerp(t);
        }
        out
    }

    /// Every channel read at the positions; each speed byte and duration is that of the frame
    /// at (or just before) its position.
    pub fn apply(&self, motion: &mut Motion) {
        for channel in &mut motion.channels {
            channel.samples = self.read(&channel.samples);
        }
        if let Some(speed) = &mut motion.speed {
            *speed = self.at_or_before(speed);
        }
        if let Some(durations) = &mut motion.durations {
            *durations = self.at_or_before(durations);
        }
    }

    /// The value of the frame at or just before each position.
    fn at_or_before<T: Copy>(&self, values: &[T]) -> Vec<T> {
        self.taps
            .iter()
            .map(|&(i0, _, _)| values[i0 as usize])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_snaps() {
        let r = FrameReader::new(&[0.0, 0.25, 1.0 - 1e-12, 1.5, 2.0], 3);
        assert_eq!(r.read(&[0.0, 10.0, 30.0]), vec![0.0, 2.5, 10.0, 20.0, 30.0]);
        assert_eq!(r.taps[2], (1, 1, 0.0));
    }

    #[test]
    fn no_frames_read_nothing_and_a_wrong_length_is_refused() {
        let empty = FrameReader::new(&[0.0, 0.5], 0);
        assert_eq!(empty.read(&[]), Vec::<f32>::new());
        let r = FrameReader::new(&[0.0, 2.0], 3);
        let short = std::panic::catch_unwind(|| r.read(&[1.0, 2.0]));
        assert!(
            short.is_err(),
            "two samples for a three-frame reader must not be read"
        );
    }

    #[test]
    fn speed_bytes_and_durations_follow_the_frame_at_or_before() {
        let mut m = Motion::new(20.0, vec![crate::Channel::new("a", vec![0.0, 1.0, 2.0])]);
        m.speed = Some(vec![1, 2, 3]);
        m.durations = Some(vec![0.1, 0.2, 0.3]);
        FrameReader::new(&[0.0, 0.5, 1.9999999999, 2.0], 3).apply(&mut m);
        assert_eq!(m.speed, Some(vec![1, 1, 3, 3]));
        assert_eq!(m.durations, Some(vec![0.1, 0.1, 0.3, 0.3]));
    }
}
