//! The batch [`super::decide_execution`] proposes: every event stamped with the batch's time,
//! or a tick's facts with the tick's end. It owns the stamping only; it must not decide what
//! is pushed.

use lfd_core::{Event, Proposed};

/// The batch being decided: each event stamped with the batch's time (a tick's facts with the
/// tick's end).
pub(super) struct Batch<'o> {
    pub(super) now: u64,
    pub(super) out: &'o mut Vec<Proposed>,
}

impl Batch<'_> {
    #[inline]
    pub(super) fn push(&mut self, event: Event) {
        self.push_at(self.now, event);
    }

    #[inline]
    pub(super) fn push_at(&mut self, sim_time_ns: u64, event: Event) {
        self.out.push(Proposed { sim_time_ns, event });
    }
}
