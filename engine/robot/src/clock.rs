//! Precise waits for the frame clock and the simulated line.

use std::time::{Duration, Instant};

/// How much of a wait is spun instead of slept: the OS wakes a sleeping thread up to a few
/// hundred microseconds late, which would eat the player's 1 ms lateness budget.
pub const SPIN: Duration = Duration::from_micros(1500);

/// Waits until `deadline`: sleeps most of the way, then spins (yielding) for the last stretch.
pub fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline <= now {
        return;
    }
    let left = deadline - now;
    if left > SPIN {
        std::thread::sleep(left - SPIN);
    }
    while Instant::now() < deadline {
        std::thread::yield_now();
    }
}
