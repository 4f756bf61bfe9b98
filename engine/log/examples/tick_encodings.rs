//! Does the compact encoding of the 1 kHz channels still pay once chunks are compressed
//! (issue 25 §2)? On one log's events: every event message encoded plainly (the envelope's
//! bincode, as versions 1 and 2 wrote) and in this build's compact encoding
//! (`lfd_log::compact::Compactor`: version 4's prediction), cut into chunks where the writer
//! cuts them (at each snapshot and each new simulated second, at most 1 MiB), each chunk
//! compressed with zstd at the log's level on one thread. Prints the payload bytes and the
//! compressed bytes of the event messages for both (snapshots left out: they are the same).
//!
//! Usage: `cargo run --release -p lfd-log --example tick_encodings -- LOG.mcap`;
//! `tools/bench/log_trust.sh` runs it.

use lfd_core::types::NS_PER_S;
use lfd_log::compact::Compactor;
use lfd_log::writer::{CHUNK_SIZE_BYTES, ZSTD_LEVEL};

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: tick_encodings LOG.mcap");
    let reader = lfd_log::LogReader::open(std::path::Path::new(&path)).expect("open the log");
    let snapshots: std::collections::BTreeSet<u64> =
        reader.snapshots().iter().map(|s| s.after_seq).collect();
    let mut results = Vec::new();
    for compact in [false, true] {
        let (mut chunk, mut payload, mut zipped) = (Vec::new(), 0usize, 0usize);
        let mut close = |chunk: &mut Vec<u8>| {
            if !chunk.is_empty() {
                zipped += zstd::bulk::compress(chunk, ZSTD_LEVEL).expect("zstd").len();
                chunk.clear();
            }
        };
        let (mut c, mut buf, mut second) = (Compactor::default(), Vec::new(), None);
        for env in reader.events_from(0).expect("events") {
            let env = env.expect("a readable log");
            let s = env.sim_time_ns / NS_PER_S;
            if second != Some(s) || chunk.len() as u64 >= CHUNK_SIZE_BYTES {
                close(&mut chunk);
                second = Some(s);
            }
            if compact {
                c.encode(&env, &mut buf);
            } else {
                buf = lfd_core::codec::encode(&env);
            }
            payload += buf.len();
            chunk.extend_from_slice(&buf);
            if snapshots.contains(&env.seq) {
                close(&mut chunk);
                c.reset();
            }
        }
        close(&mut chunk);
        results.push((compact, payload, zipped));
    }
    println!(
        "{path}: the event messages, chunked as the writer chunks them, zstd level {ZSTD_LEVEL}"
    );
    println!("| encoding | payload MiB | zstd chunks MiB |");
    println!("|---|---:|---:|");
    for (compact, payload, zipped) in results {
        let name = if compact {
            "compact (version 4: predicted)"
        } else {
            "plain bincode (versions 1–2)"
        };
        println!(
            "| {name} | {:.1} | {:.1} |",
            payload as f64 / 1048576.0,
            zipped as f64 / 1048576.0
        );
    }
}
