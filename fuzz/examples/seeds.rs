//! Writes the seed corpora of the fuzz targets into `fuzz/corpus/<target>/` from the real
//! files: every scenario of `scenarios/` and the object database (scenario target, first byte
//! 0 = scenario, 1 = database), the recorded demonstration and a short cut of it (CSV target),
//! and small real logs written by lfd-log's own `Recorder` from its test run generator (log
//! target): one as written (LZ4 chunks, CRCs), and the same records rewritten uncompressed with the
//! CRCs left out, so that mutations reach the records and the bincode payloads instead of
//! failing the chunk's decompression or CRC. Run from the repository root:
//! `cargo +nightly run --manifest-path fuzz/Cargo.toml --example seeds`.

#[path = "../../engine/log/src/testkit.rs"]
mod testkit;

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use lfd_core::{reduce, State};
use lfd_log::{Recorder, RunMeta};
use mcap::records::Record;
use testkit::{Run, Shape};

fn put(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::create_dir_all(dir).expect("create the corpus directory");
    std::fs::write(dir.join(name), bytes).expect("write a seed");
    println!("{}: {} bytes", dir.join(name).display(), bytes.len());
}

fn log_bytes(shape: Shape) -> Vec<u8> {
    let model = testkit::model();
    let mut rec = Recorder::in_memory("seed.mcap", &model.sources, &RunMeta::of_model(&model))
        .expect("recorder");
    let mut state = State::initial(&model);
    for env in Run::all(&model, shape) {
        reduce(&model, &mut state, &env).expect("the test run is valid");
        rec.record(&env, &state).expect("record");
    }
    rec.finish().expect("finish").into_inner()
}

/// The same records, uncompressed and without CRCs (a chunk per snapshot, as the writer does).
fn plain(bytes: &[u8]) -> Vec<u8> {
    let opts = lfd_log::write_options()
        .compression(None)
        .chunk_size(Some(16 * 1024))
        .calculate_chunk_crcs(false)
        .calculate_data_section_crc(false)
        .calculate_summary_section_crc(false)
        .calculate_attachment_crcs(false);
    let mut w = mcap::Writer::with_options(Cursor::new(Vec::new()), opts).expect("writer");
    let mut schemas: BTreeMap<u16, u16> = BTreeMap::new();
    let mut channels: BTreeMap<u16, u16> = BTreeMap::new();
    let mut snapshot_channel = None;
    for rec in mcap::read::ChunkFlattener::new(bytes).expect("reader") {
        match rec.expect("a valid seed log") {
            Record::Schema { header, data } => {
                let id = w
                    .add_schema(&header.name, &header.encoding, &data)
                    .expect("schema");
                schemas.insert(header.id, id);
            }
            Record::Channel(c) => {
                if channels.contains_key(&c.id) {
                    continue;
                }
                let id = w
                    .add_channel(
                        schemas[&c.schema_id],
                        &c.topic,
                        &c.message_encoding,
                        &c.metadata,
                    )
                    .expect("channel");
                if c.topic == "/snapshot" {
                    snapshot_channel = Some(id);
                }
                channels.insert(c.id, id);
            }
            Record::Message { mut header, data } => {
                header.channel_id = channels[&header.channel_id];
                if Some(header.channel_id) == snapshot_channel {
                    w.flush().expect("flush");
                }
                w.write_to_known_channel(&header, &data).expect("message");
            }
            Record::Metadata(m) => w.write_metadata(&m).expect("metadata"),
            Record::Attachment { header, data, .. } => w
                .attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .expect("attachment"),
            Record::DataEnd(_) => break,
            _ => {}
        }
    }
    w.finish().expect("finish");
    w.into_inner().into_inner()
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let corpus = root.join("fuzz/corpus");
    let scenarios = root.join("scenarios");

    let mut names: Vec<_> = std::fs::read_dir(&scenarios)
        .expect("scenarios/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    for p in names {
        let name = p
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("x")
            .to_string();
        let mode = u8::from(name == "objects.toml");
        let mut bytes = vec![mode];
        bytes.extend(std::fs::read(&p).expect("read a scenario"));
        put(&corpus.join("scenario"), &name, &bytes);
    }

    let csv =
        std::fs::read_to_string(scenarios.join("demos/cucumber_mocap_60hz.csv")).expect("csv");
    put(
        &corpus.join("demo_csv"),
        "cucumber_mocap_60hz.csv",
        csv.as_bytes(),
    );
    let short: String = csv.lines().take(40).map(|l| format!("{l}\n")).collect();
    put(&corpus.join("demo_csv"), "short.csv", short.as_bytes());

    let micro = Shape {
        frames: 6,
        piks: 2,
        attempts: 1,
        ticks_per_attempt: 40,
        idle_ticks: 10,
    };
    let logs = corpus.join("log_reader");
    for (name, shape) in [("micro", micro), ("tiny", Shape::TINY)] {
        let bytes = log_bytes(shape);
        put(&logs, &format!("{name}.mcap"), &bytes);
        put(&logs, &format!("{name}_plain.mcap"), &plain(&bytes));
    }
}
