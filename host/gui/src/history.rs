//! Undo and redo: a stack of whole snapshots of what the user edits
//! (curves, chain, parameters). Snapshots are small next to the picture,
//! and a snapshot stack cannot get out of step the way inverse operations
//! can. A drag is one step: the window records once when it starts.

/// Undo and redo stacks of `T`.
#[derive(Clone, Debug)]
pub struct History<T> {
    undo: Vec<T>,
    redo: Vec<T>,
    limit: usize,
}

impl<T: Clone + PartialEq> History<T> {
    /// At most `limit` steps back (the oldest are dropped).
    pub fn new(limit: usize) -> Self {
        Self {
            undo: Vec::new(),
            redo: Vec::new(),
            limit: limit.max(1),
        }
    }

    /// `before` is the state just before an edit. Clears redo; records
    /// nothing when the last step already is `before`.
    pub fn record(&mut self, before: &T) {
        if self.undo.last() == Some(before) {
            return;
        }
        self.undo.push(before.clone());
        if self.undo.len() > self.limit {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    /// Drop the last record if the edit it began changed nothing (a click
    /// without a drag).
    pub fn discard_if_unchanged(&mut self, now: &T) {
        if self.undo.last() == Some(now) {
            self.undo.pop();
        }
    }

    /// The state before the last edit; `current` goes on the redo stack.
    pub fn undo(&mut self, current: &T) -> Option<T> {
        let s = self.undo.pop()?;
        self.redo.push(current.clone());
        Some(s)
    }

    /// The state the last undo left; `current` goes back on the undo stack.
    pub fn redo(&mut self, current: &T) -> Option<T> {
        let s = self.redo.pop()?;
        self.undo.push(current.clone());
        Some(s)
    }

    /// Whether there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undo_and_redo_walk_the_states_back_and_forth() {
        let mut h = History::new(10);
        let mut s = 0;
        for next in 1..=3 {
            h.record(&s);
            s = next;
        }
        assert_eq!(h.undo(&s), Some(2));
        s = 2;
        assert_eq!(h.undo(&s), Some(1));
        s = 1;
        assert_eq!(h.redo(&s), Some(2));
        s = 2;
        // A new edit after an undo drops the redo branch.
        h.record(&s);
        s = 7;
        assert!(!h.can_redo());
        assert_eq!(h.undo(&s), Some(2));
        assert_eq!(h.undo(&2), Some(1));
        assert_eq!(h.undo(&1), Some(0));
        assert_eq!(h.undo(&0), None);
    }

    #[test]
    fn a_click_without_change_leaves_no_step_and_the_limit_holds() {
        let mut h = History::new(2);
        h.record(&5);
        h.discard_if_unchanged(&5);
        assert!(!h.can_undo());
        for s in 0..5 {
            h.record(&s);
        }
        assert_eq!(h.undo(&9), Some(4));
        assert_eq!(h.undo(&4), Some(3));
        assert_eq!(h.undo(&3), None, "only two steps kept");
    }
}
