//! What compressing a log's chunks would give (issue 25 §2, a measurement before schema
//! version 4): every chunk of an uncompressed (version-3) log compressed on its own, as the
//! writer would, with LZ4 (frame format, level 1: version 2's option) and zstd (levels 1 and 3),
//! on one thread. Prints per codec the file size the log would have (its chunks replaced by the
//! compressed ones, each naming its codec; the rest of the file unchanged), the ratio, the compression time of all
//! chunks (the writer thread's added work) and the decompression time (the reader's). The
//! bytes are deterministic (one chunk at a time, one thread); the times depend on the load.
//!
//! Usage: `cargo run --release -p lfd-log --example chunk_compression -- LOG.mcap [ROUNDS]`
//! (default 3; prints the best time of each); `tools/bench/log_trust.sh` runs it.

use std::io::{Read as _, Write as _};
use std::time::Instant;

#[allow(clippy::disallowed_methods)] // a benchmark measures wall time
fn best(rounds: usize, mut f: impl FnMut()) -> f64 {
    let mut b = f64::INFINITY;
    for _ in 0..rounds {
        let t = Instant::now();
        f();
        b = b.min(t.elapsed().as_secs_f64());
    }
    b
}

fn lz4(data: &[u8]) -> Vec<u8> {
    let mut e = lz4::EncoderBuilder::new()
        .level(1)
        .build(Vec::with_capacity(data.len()))
        .expect("lz4 encoder");
    e.write_all(data).expect("lz4");
    let (out, r) = e.finish();
    r.expect("lz4 finish");
    out
}

fn unlz4(data: &[u8], size: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(size);
    lz4::Decoder::new(data)
        .expect("lz4 decoder")
        .read_to_end(&mut out)
        .expect("lz4 data");
    out
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: chunk_compression LOG.mcap [ROUNDS]");
    let rounds: usize = args.next().map_or(3, |r| r.parse().expect("ROUNDS"));
    let bytes = std::fs::read(&path).expect("read the log");
    let summary = mcap::Summary::read(&bytes)
        .expect("a log with a summary")
        .expect("summary");
    let chunks: Vec<&[u8]> = summary
        .chunk_indexes
        .iter()
        .map(|c| {
            assert!(c.compression.is_empty(), "an uncompressed (version-3) log");
            let at = c.compressed_data_offset().expect("offset") as usize;
            &bytes[at..at + c.compressed_size as usize]
        })
        .collect();
    let raw: usize = chunks.iter().map(|c| c.len()).sum();
    let rest = bytes.len() - raw;
    println!(
        "{path}: {:.1} MiB, {} chunks holding {:.1} MiB uncompressed; best of {rounds}",
        bytes.len() as f64 / 1048576.0,
        chunks.len(),
        raw as f64 / 1048576.0
    );
    println!(
        "| codec | file MiB | of the v3 file | compress all chunks (ms) | decompress all (ms) |"
    );
    println!("|---|---:|---:|---:|---:|");
    /// Name, the chunk's `compression` string, compress, decompress.
    type Codec = (
        &'static str,
        &'static str,
        Box<dyn Fn(&[u8]) -> Vec<u8>>,
        Box<dyn Fn(&[u8], usize) -> Vec<u8>>,
    );
    let codecs: Vec<Codec> = vec![
        ("LZ4 level 1", "lz4", Box::new(lz4), Box::new(unlz4)),
        (
            "zstd level 1",
            "zstd",
            Box::new(|d: &[u8]| zstd::bulk::compress(d, 1).expect("zstd")),
            Box::new(|d: &[u8], n| zstd::bulk::decompress(d, n).expect("zstd")),
        ),
        (
            "zstd level 3",
            "zstd",
            Box::new(|d: &[u8]| zstd::bulk::compress(d, 3).expect("zstd")),
            Box::new(|d: &[u8], n| zstd::bulk::decompress(d, n).expect("zstd")),
        ),
    ];
    for (name, tag, enc, dec) in &codecs {
        let packed: Vec<Vec<u8>> = chunks.iter().map(|c| enc(c)).collect();
        for (p, c) in packed.iter().zip(&chunks) {
            assert_eq!(dec(p, c.len()), *c, "{name}: round trip");
            assert_eq!(enc(c), *p, "{name}: deterministic bytes");
        }
        // Each chunk record also names its compression.
        let size = rest + packed.iter().map(|p| p.len() + tag.len()).sum::<usize>();
        let t_enc = best(rounds, || {
            for c in &chunks {
                std::hint::black_box(enc(c));
            }
        });
        let t_dec = best(rounds, || {
            for (p, c) in packed.iter().zip(&chunks) {
                std::hint::black_box(dec(p, c.len()));
            }
        });
        println!(
            "| {name} | {:.1} | {:.0}% | {:.0} | {:.0} |",
            size as f64 / 1048576.0,
            100.0 * size as f64 / bytes.len() as f64,
            t_enc * 1e3,
            t_dec * 1e3
        );
    }
}
