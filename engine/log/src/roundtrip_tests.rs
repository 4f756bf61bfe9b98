//! The writer/reader round trip as a property (issue 25): whatever values the 1 kHz events
//! hold — any bit pattern of any 64-bit field: NaNs with payloads, infinities, ±0, subnormals,
//! jumps across signs and exponents — the log reads back bit for bit: every event from seq 0,
//! every event from any seq (a seek that begins among predicted messages), and every snapshot,
//! its frames put back from the events.

use std::collections::BTreeMap;

use lfd_core::{Envelope, Event, State};
use proptest::prelude::*;

use crate::reader::decode_payload;
use crate::testkit::{self, Run, Shape};
use crate::{LogReader, Recorder, RunMeta};

/// The 8-byte pieces of an event (by its variant and length) that take any bits and still
/// decode to an event with those bits (numbers, not lengths or tags).
fn free_words(event: &Event, cache: &mut BTreeMap<(String, usize), Vec<usize>>) -> Vec<usize> {
    let bytes = lfd_core::codec::encode(event);
    let key = (event.name().to_string(), bytes.len());
    cache
        .entry(key)
        .or_insert_with(|| {
            let mut layout = Vec::new();
            crate::layout::layout(event, &mut layout).expect("a tick event has a layout");
            let mut at = 0;
            let mut free = Vec::new();
            for w in layout {
                let mut b = bytes.clone();
                if w == 8 {
                    b[at..at + 8].copy_from_slice(&0xfff8_0000_dead_beefu64.to_le_bytes());
                    let back = decode_payload::<Event>(&b).map(|e| lfd_core::codec::encode(&e));
                    if back.is_ok_and(|x| x == b) {
                        free.push(at);
                    }
                }
                at += w as usize;
            }
            free
        })
        .clone()
}

/// `event` with its free words replaced, in turn, by `pool`'s values where `pick` says so.
fn mutated(
    event: &Event,
    pool: &[u64],
    next: &mut usize,
    cache: &mut BTreeMap<(String, usize), Vec<usize>>,
) -> Event {
    let mut bytes = lfd_core::codec::encode(event);
    for at in free_words(event, cache) {
        let v = pool[*next % pool.len()];
        *next += 1;
        // Odd entries of the pool leave the word alone, so runs of smooth values remain.
        if v & 1 == 1 {
            bytes[at..at + 8].copy_from_slice(&v.to_le_bytes());
        }
    }
    decode_payload(&bytes).expect("free words decode")
}

fn word() -> impl Strategy<Value = u64> {
    prop_oneof![
        any::<u64>(),
        Just(f64::NAN.to_bits() | 1),
        Just(0x7ff0_0000_0000_0001 | 1),
        Just(f64::INFINITY.to_bits() | 1),
        Just(f64::NEG_INFINITY.to_bits() | 1),
        Just((-0.0f64).to_bits() | 1),
        (0u64..64).prop_map(|x| x | 1),
        any::<u32>().prop_map(|x| (f64::from(x) * 1e-300).to_bits() | 1),
        Just(2),
    ]
}

/// The synthetic run with its tick events' words drawn from `pool`, recorded, and the states.
fn record(pool: &[u64]) -> (Vec<Envelope>, Vec<State>, Vec<u8>) {
    let model = testkit::model();
    let mut rec =
        Recorder::in_memory("prop.mcap", &model.sources, &RunMeta::of_model(&model)).unwrap();
    let mut state = State::initial(&model);
    let (mut events, mut states) = (Vec::new(), Vec::new());
    let (mut next, mut cache) = (0, BTreeMap::new());
    for env in Run::all(&model, Shape::TINY) {
        lfd_core::reduce(&model, &mut state, &env).unwrap();
        let event = match &env.event {
            Event::SkillCommanded(_) | Event::WorldStepped(_) | Event::WrenchSampled(_) => {
                mutated(&env.event, pool, &mut next, &mut cache)
            }
            _ => env.event.clone(),
        };
        let env = Envelope { event, ..env };
        rec.record(&env, &state).unwrap();
        events.push(env);
        states.push(state.clone());
    }
    (events, states, rec.finish().unwrap().into_inner())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn any_values_round_trip_bit_for_bit(
        pool in prop::collection::vec(word(), 1..400),
        seeks in prop::collection::vec(any::<u16>(), 4),
    ) {
        let (events, states, bytes) = record(&pool);
        let reader = LogReader::from_bytes_named("prop.mcap", bytes).unwrap();
        let enc = |e: &Envelope| lfd_core::codec::encode(e);
        let back: Vec<Envelope> = reader.events_from(0).unwrap().map(|e| e.unwrap()).collect();
        prop_assert_eq!(back.len(), events.len());
        for (a, b) in events.iter().zip(&back) {
            prop_assert!(enc(a) == enc(b), "seq {} differs", a.seq);
        }
        for s in seeks {
            let from = u64::from(s) % events.len() as u64;
            let first = reader.events_from(from).unwrap().next().unwrap().unwrap();
            prop_assert!(enc(&first) == enc(&events[from as usize]), "seek to seq {}", from);
        }
        prop_assert!(reader.snapshots().len() >= 2);
        for s in reader.snapshots() {
            let snap = reader.read_snapshot(s.after_seq).unwrap();
            prop_assert!(
                snap.state.to_bytes() == states[s.after_seq as usize].to_bytes(),
                "the snapshot after seq {}", s.after_seq
            );
        }
    }
}
