//! Blending a change of chain: one motion run through the old chain and the new one, faded
//! from the one to the other.
//!
//! Why a cross-fade of the two results, not an interpolation of the two chains' parameters:
//! two chains need not share a stage (fear trembles, joy does not; sadness adds a posture),
//! an effect's parameters need not interpolate (words, booleans, point tables of different
//! lengths), and an effect need not be linear in its parameters. Two results on a common
//! timeline always blend, whatever made them.

use crate::Motion;

/// `to`, with its first `seconds` faded in from `from`: each frame of `to` at time `t` is
/// `(1 − w) · from(t) + w · to(t)`, with `w` rising from 0 to 1 over `seconds` as a smoothstep
/// (`3u² − 2u³`, `u = t / seconds`), so neither end of the fade starts with a jump in speed.
/// `from` is read at `t` by linear interpolation between its frames (its own timing, durations
/// and all) and holds its last frame past its end. The result keeps `to`'s frames, timing and
/// speed bytes; a channel `from` lacks is `to`'s throughout.
///
/// Both motions within a robot's joint limits give a result within them: every sample is a
/// weighted mean of two samples within the limits.
pub fn cross_fade(from: &Motion, to: &Motion, seconds: f64) -> Motion {
    let mut out = to.clone();
    if seconds.is_nan() || seconds <= 0.0 || from.frames() == 0 {
        return out;
    }
    let from_times = from.start_times();
    let to_times = to.start_times();
    for channel in &mut out.channels {
        let Some(old) = from.channel(&channel.name) else {
            continue;
        };
        for (sample, &t) in channel.samples.iter_mut().zip(&to_times) {
            if t >= seconds {
                break;
            }
            let u = t / seconds;
            let w = u * u * (3.0 - 2.0 * u);
            let was = at(&old.samples, &from_times, t);
            *sample = ((1.0 - w) * was + w * f64::from(*sample)) as f32;
        }
    }
    out
}

/// A channel's value at time `t`, linear between its frames' start `times`, held past the ends.
fn at(samples: &[f32], times: &[f64], t: f64) -> f64 {
    let next = times.partition_point(|&x| x <= t);
    match next {
        0 => f64::from(samples[0]),
        n if n >= samples.len() => f64::from(samples[samples.len() - 1]),
        n => {
            let (t0, t1) = (times[n - 1], times[n]);
            let (a, b) = (f64::from(samples[n - 1]), f64::from(samples[n]));
            a + (b - a) * (t - t0) / (t1 - t0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Channel;

    fn motion(rate_hz: f64, samples: &[f32]) -> Motion {
        Motion::new(rate_hz, vec![Channel::new("neck", samples.to_vec())])
    }

    #[test]
    fn the_fade_starts_at_the_old_result_and_ends_at_the_new() {
        // Hand-worked at 10 Hz over 0.4 s: frame times 0, 0.1, …; u = t / 0.4, w = 3u² − 2u³.
        // The old motion holds 0; the new one holds 100, so each sample is 100 w:
        // t = 0: 0; 0.1: u = 0.25, w = 0.15625; 0.2: 0.5; 0.3: u = 0.75, w = 0.84375; then 100.
        let from = motion(10.0, &[0.0; 3]);
        let to = motion(10.0, &[100.0; 7]);
        let out = cross_fade(&from, &to, 0.4);
        let expected = [0.0, 15.625, 50.0, 84.375, 100.0, 100.0, 100.0];
        for (got, want) in out.channels[0].samples.iter().zip(expected) {
            assert!((f64::from(*got) - want).abs() < 1e-4, "{got} vs {want}");
        }
    }

    #[test]
    fn the_old_result_is_read_on_the_new_timeline() {
        // The old motion at 2 Hz ramps 0, 10, 20 (0.5 s a frame); the new one at 4 Hz holds 0.
        // At t = 0.25 the old reads 5 (halfway between its first two frames); w(0.25 / 1) =
        // 3/16 − 2/64 = 0.15625, so the sample is 0.84375 · 5 = 4.21875.
        let from = motion(2.0, &[0.0, 10.0, 20.0]);
        let to = motion(4.0, &[0.0; 5]);
        let out = cross_fade(&from, &to, 1.0);
        assert!((out.channels[0].samples[1] - 4.21875).abs() < 1e-5);
        // No blend: the new result as it is.
        assert_eq!(cross_fade(&from, &to, 0.0), to);
    }
}
