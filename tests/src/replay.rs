//! Replay equals the live run: `reduce` over the log gives the live State (bincode bytes) at
//! every marker and at the end, and folding from a snapshot equals folding from seq 0.

use lfd_core::{Marker, State};
use lfd_log::{replay_until, LogReader};
use lfd_tests::sim;
use lfd_tools::run::{record, Halt};

/// Live states (bincode bytes) after every marker event, and the final state.
struct Live {
    bytes: Vec<u8>,
    at_markers: Vec<(Marker, Vec<u8>)>,
    end: Vec<u8>,
}

fn live_run(name: &str, seed: u64) -> (lfd_sim::Sim, Live) {
    let sim = sim(name, seed);
    let meta = lfd_log::RunMeta::of_model(&sim.model);
    let mut rec = lfd_log::Recorder::in_memory("replay.mcap", &sim.model.sources, &meta).unwrap();
    let mut at_markers = Vec::new();
    let state: State = record(&sim, &mut rec, |env, st| {
        if let Some(m) = Marker::of_event(env) {
            at_markers.push((m, st.to_bytes()));
        }
        Halt::No
    })
    .expect("run");
    let bytes = rec.finish().unwrap().into_inner();
    let end = state.to_bytes();
    (
        sim,
        Live {
            bytes,
            at_markers,
            end,
        },
    )
}

fn check_scenario(name: &str, seed: u64) {
    let (sim, live) = live_run(name, seed);
    let reader = LogReader::from_bytes(live.bytes).unwrap();
    assert!(reader.truncated().is_none());
    assert!(
        !live.at_markers.is_empty(),
        "{name}: the run has no markers"
    );
    for (marker, bytes) in &live.at_markers {
        let r = replay_until(&reader, &sim.model, *marker)
            .unwrap_or_else(|e| panic!("{name} {marker}: {e}"));
        assert!(
            r.state.to_bytes() == *bytes,
            "{name} seed {seed}: replay --until {marker} differs from the live state"
        );
    }
    let end = replay_until(&reader, &sim.model, Marker::End).unwrap();
    assert!(
        end.state.to_bytes() == live.end,
        "{name} seed {seed}: replay to the end differs from the live state"
    );
    assert!(
        end.folded_from_seq > 0,
        "{name}: the end should be reached from a snapshot, not from seq 0"
    );
}

#[test]
fn cucumber_replays_bit_exact_at_every_marker() {
    check_scenario("cucumber.toml", 3);
}

#[test]
fn pick_place_replays_bit_exact_at_every_marker() {
    check_scenario("pick_place.toml", 5);
}

#[test]
fn folding_from_a_snapshot_equals_folding_from_zero() {
    let (sim, live) = live_run("cucumber.toml", 9);
    let reader = LogReader::from_bytes(live.bytes).unwrap();
    let checked = lfd_log::verify_snapshots(&reader, &sim.model)
        .expect("every snapshot equals the fold from 0");
    assert!(checked >= 5, "only {checked} snapshots");
}
