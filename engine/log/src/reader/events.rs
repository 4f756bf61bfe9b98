//! The events of a log from a seq on ([`Events`], an iterator that starts at the last known
//! point before it and checks every event's continuity), and the snapshot after a seq. It only
//! reads.

use std::ops::ControlFlow;

use lfd_core::state::DemoFrame;
use lfd_core::{Channel, Envelope, Event, Marker};

use super::decode::{decode_event_from, decode_snapshot, guarded, snapshot_head, Continuity};
use super::open::LogReader;
use super::prefetch::{Pump, Span};
use crate::compact::Decoder;
use crate::error::{LogError, Place};
use crate::meta::Snapshot;

impl LogReader {
    /// The events from seq `from` to the end, decoded, in seq order. Reading starts at the
    /// last known point (snapshot or marker) before `from`, so only the chunks from there on
    /// are read.
    pub fn events_from(&self, from: u64) -> Result<Events<'_>, LogError> {
        let last = self.toc.last_seq.unwrap_or(0);
        if from > last {
            return Err(LogError::MarkerNotFound {
                file: self.name.clone(),
                marker: Marker::Seq(from),
                have: self.have_text(&Marker::Seq(from)),
            });
        }
        let lower = self.toc.time_lower_bound(from);
        let pump = guarded(&self.name, Place::File, || {
            Pump::new(self, Span::between(lower, None))
        })?;
        Ok(Events {
            reader: self,
            pump,
            from,
            cont: Continuity::new(),
            dec: self.decoder(),
            done: false,
        })
    }

    /// Reads the snapshot taken after event `after_seq`.
    pub fn read_snapshot(&self, after_seq: u64) -> Result<Snapshot, LogError> {
        let Some(entry) = self
            .toc
            .snapshots
            .iter()
            .find(|s| s.after_seq == after_seq)
            .copied()
        else {
            return Err(LogError::corrupt(
                &self.name,
                Place::Seq(after_seq),
                format!("no snapshot after seq {after_seq} in the table of contents"),
            ));
        };
        let t = entry.sim_time_ns;
        // The writer starts a chunk with every snapshot; else read from its time on.
        for span in [Span::from_snapshot(t, Some(t)), Span::between(t, Some(t))] {
            let mut found = None;
            self.scan(span, |m| {
                if m.channel == Channel::Snapshot
                    && snapshot_head(&self.name, &m)?.after_seq == after_seq
                {
                    found = Some(decode_snapshot(self, &m)?);
                    return Ok(ControlFlow::Break(()));
                }
                Ok(ControlFlow::Continue(()))
            })?;
            if let Some(s) = found {
                return Ok(s);
            }
        }
        Err(LogError::corrupt(
            &self.name,
            Place::Seq(after_seq),
            "the table of contents lists this snapshot but the log does not hold it",
        ))
    }
}

impl LogReader {
    /// The demonstration's frames as the log's `/demo/frame` events give them (read once, at
    /// the first version-4 snapshot that needs them; a truncated log gives those it holds).
    pub fn demo_frames(&self) -> Result<&[DemoFrame], LogError> {
        if let Some(f) = self.demo_frames.get() {
            return Ok(f);
        }
        let mut frames = Vec::new();
        let mut announced = None;
        for env in self.events_from(0)? {
            match env?.event {
                Event::DemoStarted(d) => announced = Some(d.frame_count as usize),
                Event::DemoFramePerceived(f) => frames.push(DemoFrame::perceived(&f)),
                _ => {}
            }
            if announced.is_some_and(|n| frames.len() >= n) {
                break;
            }
        }
        Ok(self.demo_frames.get_or_init(|| frames))
    }
}

/// The events of a log from a seq on (see [`LogReader::events_from`]).
pub struct Events<'r> {
    reader: &'r LogReader,
    pump: Pump,
    from: u64,
    cont: Continuity,
    dec: Decoder,
    done: bool,
}

impl std::fmt::Debug for Events<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Events")
            .field("from", &self.from)
            .field("next", &self.cont.next_seq)
            .finish()
    }
}

impl Iterator for Events<'_> {
    type Item = Result<Envelope, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let reader = self.reader;
        let from = self.from;
        let cont = &mut self.cont;
        let pump = &mut self.pump;
        let dec = &mut self.dec;
        let got = guarded(&reader.name, Place::File, || {
            pump.next(reader, |m| {
                if m.channel == Channel::Snapshot {
                    return Ok(None);
                }
                let Some(env) = decode_event_from(&reader.name, &m, dec, from)? else {
                    return Ok(None);
                };
                if env.seq < from {
                    return Ok(None);
                }
                if cont.next_seq.is_none() && env.seq != from {
                    return Err(LogError::corrupt(
                        &reader.name,
                        Place::Seq(env.seq),
                        format!(
                            "reading from seq {from}, the first event found is seq {}",
                            env.seq
                        ),
                    ));
                }
                cont.check(&reader.name, &env)?;
                Ok(Some(env))
            })
        });
        match got {
            Ok(Some(env)) => Some(Ok(env)),
            Ok(None) => {
                self.done = true;
                let last = reader.toc.last_seq.unwrap_or(0);
                let next = self.cont.next_seq.unwrap_or(from);
                (next <= last).then(|| {
                    Err(LogError::corrupt(
                        &reader.name,
                        Place::Seq(next),
                        format!("the log's messages end before seq {next}; its table of contents says seq {last}"),
                    ))
                })
            }
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}
