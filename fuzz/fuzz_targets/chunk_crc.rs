//! Fuzz target: the chunk CRC path (issue 25). The input is a list of bit flips — 5 bytes each:
//! a byte offset (u32, little-endian, taken modulo the file's length) and an XOR mask — applied
//! to the committed version-4 golden log (zstd chunks, the format written now; `cargo test` also
//! applies the kept flips to the version-3 one). The property is stronger than "no panic": a read
//! that succeeds returns the intact log's events, and a fold that succeeds ends in the intact
//! log's State. A flip that reaches the user unnoticed (a silent change of the history) fails
//! the target. Its corpus starts from `tests/fuzz-regressions/chunk_crc/` (flips inside a
//! chunk, in a chunk's header and CRC field, in the summary), which `cargo test` runs through
//! the same property (`tests/src/fuzz_regressions.rs`).

#![no_main]

use std::sync::OnceLock;

use lfd_core::{Envelope, Model};
use lfd_log::{fold_all, LogReader};
use libfuzzer_sys::fuzz_target;

const LOG: &[u8] = include_bytes!("../../golden/logs/v4-cucumber_short.mcap");

struct Intact {
    model: Model,
    events: Vec<Envelope>,
    state: Vec<u8>,
}

fn intact() -> &'static Intact {
    static I: OnceLock<Intact> = OnceLock::new();
    I.get_or_init(|| {
        let r = LogReader::from_bytes(LOG.to_vec()).expect("the golden log opens");
        let model = r.compile_model().expect("its model compiles");
        let events = r
            .events_from(0)
            .expect("events")
            .collect::<Result<Vec<_>, _>>()
            .expect("the golden log reads");
        let state = fold_all(&r, &model, |_, _| {}).expect("folds").to_bytes();
        Intact {
            model,
            events,
            state,
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let ok = intact();
    let mut bytes = LOG.to_vec();
    for flip in data.chunks_exact(5).take(64) {
        let at = u32::from_le_bytes([flip[0], flip[1], flip[2], flip[3]]) as usize % bytes.len();
        bytes[at] ^= flip[4];
    }
    let Ok(r) = LogReader::from_bytes(bytes) else {
        return;
    };
    if let Ok(events) = r.events_from(0).and_then(|e| e.collect::<Result<Vec<_>, _>>()) {
        assert!(
            events == ok.events,
            "a flipped log read without an error, with other events"
        );
    }
    if let Ok(state) = fold_all(&r, &ok.model, |_, _| {}) {
        assert!(
            state.to_bytes() == ok.state,
            "a flipped log folded without an error, to another State"
        );
    }
});
