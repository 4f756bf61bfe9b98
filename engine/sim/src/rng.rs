//! The named random streams of a run (DESIGN §6): one ChaCha8 stream per purpose, seeded from
//! the run seed, positioned by a word position that lives in State, so a resumed run draws the
//! same numbers. Floats are mapped by our own code (no distribution crate), Gaussians by
//! Box–Muller on libm. This module owns the mapping; it never stores a position itself.

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use std::cell::RefCell;

/// The purpose of a stream; the value is the ChaCha stream id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Demonstration rendering (Kinect noise, dropouts) and per-run demonstrator variation.
    Demo = 1,
    /// Sensors during execution (F/T noise, camera) and per-individual vegetable draws.
    Sensor = 2,
    /// The learner's exploration.
    Explore = 3,
    /// The camera's state-detection errors (`world::camera`): counter-based, positioned by the
    /// camera frame and object (`world::camera::word_pos`), both of which State holds.
    Camera = 4,
    /// The world's true class values (`world::truth`): counter-based like `Camera`, drawn once
    /// per run at fixed word positions (`world::truth::word_pos`, one ChaCha block per class
    /// and field), so every draw is a pure function of the run seed and no position lives in
    /// State.
    Truth = 5,
    /// The simulated coach's mistakes (`coach::Simulated`): counter-based, positioned by the
    /// attempt judged (State holds it), one ChaCha block per attempt.
    Coach = 6,
}

/// A stream positioned at a word.
#[derive(Debug, Clone)]
pub struct StreamRng {
    rng: ChaCha8Rng,
    seed: u64,
}

thread_local! {
    /// The last stream dropped on this thread, with its run seed: the sensor stream is reopened
    /// every tick at the position the previous tick left it, and seeding plus repositioning
    /// (which computes a block) was ≈ 2% of the simulation thread. Scratch, not State: a hit is
    /// only taken at the exact (seed, stream, word position) asked for, where a ChaCha stream's
    /// output is fully determined, so it returns the numbers a fresh stream would.
    static LAST: RefCell<Option<(u64, ChaCha8Rng)>> = const { RefCell::new(None) };
}

impl StreamRng {
    /// The stream `stream` of run `seed`, at `word_pos`.
    pub fn at(seed: u64, stream: Stream, word_pos: u128) -> StreamRng {
        let reused = LAST.with_borrow_mut(|last| match last.take() {
            Some((s, rng))
                if s == seed
                    && rng.get_stream() == stream as u64
                    && rng.get_word_pos() == word_pos =>
            {
                Some(rng)
            }
            other => {
                *last = other;
                None
            }
        });
        let rng = reused.unwrap_or_else(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream as u64);
            rng.set_word_pos(word_pos);
            rng
        });
        StreamRng { rng, seed }
    }

    /// The position to store in the event that used the stream.
    pub fn word_pos(&self) -> u128 {
        self.rng.get_word_pos()
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Box–Muller's radius and angle from the next two uniforms: a standard normal pair is
    /// `(r·cos θ, r·sin θ)`.
    fn box_muller_polar(&mut self) -> (f64, f64) {
        let u1 = 1.0 - self.uniform(); // (0, 1]: log is finite
        let u2 = self.uniform();
        (
            libm::sqrt(-2.0 * libm::log(u1)),
            2.0 * core::f64::consts::PI * u2,
        )
    }

    /// Standard normal by Box–Muller (one value per two uniforms; the pair's second is dropped
    /// so that the stream position alone defines the next value).
    pub fn gaussian(&mut self) -> f64 {
        let (r, theta) = self.box_muller_polar();
        r * libm::cos(theta)
    }

    /// Two independent standard normals from two uniforms (Box–Muller, both outputs used; the
    /// sensors draw three-axis noise this way).
    #[inline]
    pub fn gaussian_pair(&mut self) -> (f64, f64) {
        let (r, theta) = self.box_muller_polar();
        let (s, c) = libm::sincos(theta);
        (r * c, r * s)
    }

    /// Uniform integer in [0, n) (n > 0), by rejection so it is unbiased.
    pub fn below(&mut self, n: u32) -> u32 {
        assert!(n > 0, "below(0)");
        let zone = u32::MAX - (u32::MAX % n);
        loop {
            let v = self.rng.next_u32();
            if v < zone {
                return v % n;
            }
        }
    }

    /// True with probability p.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }
}

impl Drop for StreamRng {
    fn drop(&mut self) {
        // During thread teardown the memo may be gone already; nothing is lost without it.
        let _ = LAST.try_with(|last| {
            if let Ok(mut last) = last.try_borrow_mut() {
                *last = Some((self.seed, self.rng.clone()));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn position_reproduces_the_stream() {
        let mut a = StreamRng::at(7, Stream::Sensor, 0);
        let _ = a.gaussian();
        let pos = a.word_pos();
        let next = a.uniform();
        let mut b = StreamRng::at(7, Stream::Sensor, pos);
        assert_eq!(b.uniform().to_bits(), next.to_bits());
    }

    fn fresh(seed: u64, stream: Stream, pos: u128) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream as u64);
        rng.set_word_pos(pos);
        rng
    }

    #[test]
    fn a_reopened_stream_draws_what_a_fresh_one_draws() {
        let mut pos = 5;
        for (seed, stream) in [
            (7, Stream::Sensor),
            (7, Stream::Sensor),
            (8, Stream::Sensor),
        ]
        .into_iter()
        .chain([
            (8, Stream::Explore),
            (8, Stream::Explore),
            (7, Stream::Sensor),
        ]) {
            let mut r = StreamRng::at(seed, stream, pos);
            let mut f = fresh(seed, stream, pos);
            for _ in 0..3 {
                assert_eq!(r.rng.next_u64(), f.next_u64(), "seed {seed} pos {pos}");
            }
            pos = r.word_pos();
            // `r` drops here and becomes the memo the next iteration may reuse.
        }
    }

    #[test]
    fn streams_differ() {
        let mut a = StreamRng::at(7, Stream::Demo, 0);
        let mut b = StreamRng::at(7, Stream::Explore, 0);
        assert_ne!(a.uniform().to_bits(), b.uniform().to_bits());
    }

    #[test]
    fn gaussian_has_unit_variance() {
        let mut r = StreamRng::at(1, Stream::Sensor, 0);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| r.gaussian()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
    }
}
