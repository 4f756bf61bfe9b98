//! Syncing a log file to disk while it is being written, so that the final `fsync` of
//! [`crate::writer::Recorder::finish_file`] has only the last chunks left to write (issue 26:
//! the final sync of a 21 MiB log took about 33 ms, a tenth of the run). It owns a thread that
//! calls `fdatasync` when poked and remembers the first error; it never writes the file and
//! decides nothing about its bytes, so a run's log is the same with or without it.
//!
//! The thread syncs through a file description of its own (the file opened again, not a
//! duplicate of the writer's): Linux reports a write-back error once per description, and a
//! shared one would let the background sync take the error the final sync must report. The
//! error the thread saw is reported as well ([`Syncer::finish`]).

use std::fs::File;
use std::path::Path;
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// A background `fdatasync` of one file.
#[derive(Debug)]
pub(crate) struct Syncer {
    tx: Option<SyncSender<()>>,
    handle: Option<JoinHandle<()>>,
    error: Arc<Mutex<Option<std::io::Error>>>,
}

impl Syncer {
    /// A syncer of the file at `path`; None when the file cannot be opened again or no thread
    /// can be started (then the final sync does all the work, as before).
    pub(crate) fn spawn(path: &Path) -> Option<Syncer> {
        let file = File::open(path).ok()?;
        // One poke waits while a sync runs; more coalesce into it.
        let (tx, rx) = sync_channel::<()>(1);
        let error = Arc::new(Mutex::new(None));
        let seen = Arc::clone(&error);
        let handle = std::thread::Builder::new()
            .name("lfd-log-sync".into())
            .spawn(move || {
                for () in rx {
                    if let Err(e) = file.sync_data() {
                        if let Ok(mut slot) = seen.lock() {
                            slot.get_or_insert(e);
                        }
                        return;
                    }
                }
            })
            .ok()?;
        Some(Syncer {
            tx: Some(tx),
            handle: Some(handle),
            error,
        })
    }

    /// Asks for a sync of what has reached the file so far; returns at once.
    pub(crate) fn poke(&self) {
        if let Some(tx) = &self.tx {
            // Full: a sync is already asked for, which covers this one. Disconnected: the thread
            // met an error and stopped; `finish` reports it.
            let _ = tx.try_send(());
        }
    }

    /// Stops the thread (after the sync it is running) and returns the error it met, if any.
    pub(crate) fn finish(mut self) -> Option<std::io::Error> {
        self.stop();
        self.error.lock().ok().and_then(|mut e| e.take())
    }

    fn stop(&mut self) {
        drop(self.tx.take());
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

impl Drop for Syncer {
    /// No thread is left syncing a file its writer has given up.
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn a_poked_syncer_syncs_and_stops_without_an_error() {
        let dir = std::env::temp_dir().join(format!("lfd-syncer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("log.mcap");
        let mut f = File::create(&path).unwrap();
        let s = Syncer::spawn(&path).expect("a syncer of a file that exists");
        for _ in 0..5 {
            f.write_all(&[7u8; 4096]).unwrap();
            s.poke();
        }
        assert!(s.finish().is_none());
        assert_eq!(std::fs::metadata(&path).unwrap().len(), 5 * 4096);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn no_syncer_for_a_file_that_is_not_there() {
        assert!(Syncer::spawn(Path::new("/nonexistent/lfd/log.mcap")).is_none());
    }
}
