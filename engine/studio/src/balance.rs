//! Balance in the studio: each result judged as the robot plays it (`adverb-robot`'s
//! `balance::played`), the frames under the margin marked on the timeline, and the support
//! polygon, the centre of mass and the zero-moment point at the cursor drawn under the figure.

use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;
use adverb_motion::robot::balance::BalanceReport;

use crate::protocol::{BalanceMarks, PoseBalance};
use crate::wire;

/// Past this many frames a result is not judged on every edit (the check costs a few
/// microseconds a frame; a drag step has 16 ms).
pub const MAX_FRAMES: usize = 5000;

/// `motion`'s balance on `robot`, and what the timeline shows of it.
pub fn judge(motion: &Motion, robot: &RobotProfile) -> (Option<BalanceReport>, BalanceMarks) {
    let n = motion.frames();
    if n > MAX_FRAMES {
        let summary = format!(
            "balance not checked here: {n} frames, more than {MAX_FRAMES} (adverb balance checks any length)"
        );
        return (
            None,
            BalanceMarks {
                below: Vec::new(),
                summary,
            },
        );
    }
    match adverb_robot::balance::played(motion, robot) {
        Ok(report) => {
            let mut below: Vec<usize> = report
                .below()
                .into_iter()
                .map(|i| wire::sent_index(i, n))
                .collect();
            below.dedup();
            let summary = report
                .warning()
                .map_or_else(|| report.summary(), |w| format!("balance: {w}"));
            (Some(report), BalanceMarks { below, summary })
        }
        Err(e) => (
            None,
            BalanceMarks {
                below: Vec::new(),
                summary: e.to_string(),
            },
        ),
    }
}

/// Frame `frame`'s balance for the 3D view, in the figure's millimetres.
pub fn at(report: &BalanceReport, frame: usize) -> Option<PoseBalance> {
    let row = report.rows.get(frame)?;
    let mm = |p: [f64; 2]| [p[0] * 1000.0, p[1] * 1000.0];
    Some(PoseBalance {
        polygon: row.support.polygon.corners.iter().map(|c| mm(*c)).collect(),
        com: mm([row.com_ground[0], row.com_ground[1]]),
        zmp: if row.zmp[0].is_finite() {
            mm(row.zmp)
        } else {
            mm([row.com_ground[0], row.com_ground[1]])
        },
        com_margin_mm: row.com.distance * 1000.0,
        zmp_margin_mm: (row.zmp_margin.distance * 1000.0).max(-1e6),
        min_margin_mm: report.min_margin_m * 1000.0,
    })
}
