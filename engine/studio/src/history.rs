//! Undo and redo: the states before each edit, with a label for each. One history per session,
//! shared by its tabs. The steps of one gesture (a slider's drag, a number typed digit by
//! digit) are one step: an edit that continues the last one's gesture adds none.

use serde::{Deserialize, Serialize};

/// The most steps kept; the oldest go first.
pub const MAX_STEPS: usize = 500;

/// One step: what it did, and the state before it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step<T> {
    pub label: String,
    pub state: T,
}

/// The undo and redo stacks, newest last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct History<T> {
    undo: Vec<Step<T>>,
    redo: Vec<Step<T>>,
    /// The gesture the newest step belongs to (not kept across a restart: the page's gesture
    /// numbers start again).
    #[serde(skip)]
    gesture: Option<String>,
    /// Bumped whenever the stacks change, so the tabs are told only then.
    #[serde(skip)]
    revision: u64,
}

impl<T> Default for History<T> {
    fn default() -> Self {
        History {
            undo: Vec::new(),
            redo: Vec::new(),
            gesture: None,
            revision: 0,
        }
    }
}

impl<T: Clone + PartialEq> History<T> {
    /// Notes an edit about to change the state `before` gives: a new step, unless it
    /// continues the newest step's `gesture` (then `before` is not called: a drag step costs
    /// no copy of the state). Any redo is gone, as in every editor. Whether a step was added.
    pub fn record(
        &mut self,
        label: String,
        gesture: Option<String>,
        before: impl FnOnce() -> T,
    ) -> bool {
        let continues = gesture.is_some() && gesture == self.gesture;
        self.gesture = gesture;
        if continues {
            return false;
        }
        self.redo.clear();
        self.undo.push(Step {
            label,
            state: before(),
        });
        if self.undo.len() > MAX_STEPS {
            self.undo.remove(0);
        }
        self.revision += 1;
        true
    }

    /// Forgets the newest step if it changed nothing (an edit that was refused, say).
    pub fn drop_if_unchanged(&mut self, now: &T) {
        if self.undo.last().is_some_and(|s| &s.state == now) {
            self.undo.pop();
            self.gesture = None;
            self.revision += 1;
        }
    }

    /// A number that changes whenever the steps do.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The state before the newest step, which `now` replaces on the redo stack.
    pub fn undo(&mut self, now: &T) -> Option<Step<T>> {
        let step = self.undo.pop()?;
        self.redo.push(Step {
            label: step.label.clone(),
            state: now.clone(),
        });
        self.gesture = None;
        self.revision += 1;
        Some(step)
    }

    /// The state the newest undo replaced, which `now` replaces on the undo stack.
    pub fn redo(&mut self, now: &T) -> Option<Step<T>> {
        let step = self.redo.pop()?;
        self.undo.push(Step {
            label: step.label.clone(),
            state: now.clone(),
        });
        self.gesture = None;
        self.revision += 1;
        Some(step)
    }

    /// The labels of the steps that can be undone and redone, oldest first.
    pub fn labels(&self) -> (Vec<String>, Vec<String>) {
        let names = |v: &[Step<T>]| v.iter().map(|s| s.label.clone()).collect();
        (names(&self.undo), names(&self.redo))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gesture_is_one_step_and_undo_redo_walk_the_states() {
        let mut h = History::default();
        let mut x = 0;
        for (label, gesture, value) in [
            ("a", None, 1),
            ("drag", Some("g1"), 2),
            ("drag", Some("g1"), 3),
            ("drag", Some("g1"), 4),
            ("drag", Some("g2"), 5),
        ] {
            h.record(label.into(), gesture.map(String::from), || x);
            x = value;
        }
        assert_eq!(h.labels().0, ["a", "drag", "drag"]);
        x = h.undo(&x).unwrap().state;
        assert_eq!(x, 4);
        x = h.undo(&x).unwrap().state;
        assert_eq!(x, 1, "the whole first drag at once");
        x = h.redo(&x).unwrap().state;
        assert_eq!(x, 4);
        assert_eq!(h.labels().1, ["drag"]);
        // A new edit ends the redo.
        h.record("b".into(), None, || x);
        assert!(h.labels().1.is_empty());
    }

    #[test]
    fn an_edit_that_changed_nothing_leaves_no_step() {
        let mut h = History::default();
        h.record("refused".into(), None, || 7);
        h.drop_if_unchanged(&7);
        assert!(h.labels().0.is_empty());
    }
}
