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

/// Reads `read` every 50 ms until two reads agree (the servos stopped moving), for at most
/// `within`: the last read, and whether it settled.
pub fn settled<T: PartialEq, E>(
    within: Duration,
    mut read: impl FnMut() -> Result<T, E>,
) -> Result<(T, bool), E> {
    let deadline = Instant::now() + within;
    let mut last = read()?;
    loop {
        std::thread::sleep(Duration::from_millis(50));
        let again = read()?;
        if again == last {
            return Ok((last, true));
        }
        last = again;
        if Instant::now() > deadline {
            return Ok((last, false));
        }
    }
}
