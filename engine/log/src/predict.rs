//! The body of a predicted message (schema version 4, [`crate::compact`]): each number of a
//! 1 kHz event is stored as its difference from a prediction made from the channel's two
//! previous messages, in as few bytes as it needs, so that the zstd compressor of the chunk
//! meets the widths (which repeat) together and the residuals' bytes without the zero bytes
//! above them.
//!
//! The event's bincode bytes are cut along the layout of the channel's last whole message
//! ([`crate::layout`]); every piece whose width is a multiple of 8 bytes is a run of 64-bit
//! little-endian words, every other piece a run of single bytes. A word's prediction is the
//! linear extrapolation `2·w₁ − w₂` of the two previous messages' words (or `w₁` when only one
//! is known), its residual the zigzag of `w − prediction`, all in wrapping integer arithmetic
//! on the bits: a float that moves smoothly moves its bits nearly linearly, and integer
//! arithmetic is the same on every machine (no float rounding, no NaN payloads). A byte's
//! residual is its XOR with the previous message's byte. The body is then the widths of the
//! words' residuals in bytes (0–8), two to a byte (the first in the low nibble), the
//! residuals' low bytes (little-endian, each its width), then the single bytes' residuals. A
//! body cut or lengthened by any byte is an error. Nothing here names a field.
//!
//! Measured on the default run's log (`engine/log/examples/tick_encodings.rs`, BENCHMARKS.md):
//! in zstd chunks the event messages take 29% fewer bytes predicted than as plain bincode.

/// How a body is cut for the prediction: the byte offsets of its 64-bit words and of its
/// single bytes (together they cover every byte once).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct Units {
    wide: Vec<u32>,
    single: Vec<u32>,
}

/// The units of a body cut along `layout` (the widths of its pieces, summing to its length).
pub(crate) fn units(layout: &[u32], out: &mut Units) {
    out.wide.clear();
    out.single.clear();
    let mut at = 0u32;
    for &w in layout {
        if w % 8 == 0 {
            out.wide.extend((0..w / 8).map(|k| at + 8 * k));
        } else {
            out.single.extend(at..at + w);
        }
        at += w;
    }
}

fn word(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(w)
}

fn predict(p1: &[u8], p2: Option<&[u8]>, at: usize) -> u64 {
    let w1 = word(p1, at);
    match p2 {
        Some(p2) => w1.wrapping_mul(2).wrapping_sub(word(p2, at)),
        None => w1,
    }
}

fn zigzag(d: u64) -> u64 {
    let d = d as i64;
    ((d << 1) ^ (d >> 63)) as u64
}

fn unzigzag(z: u64) -> u64 {
    (z >> 1) ^ (z & 1).wrapping_neg()
}

/// Bytes of a residual (0 for 0).
fn width(r: u64) -> usize {
    (64 - r.leading_zeros() as usize).div_ceil(8)
}

/// Appends the predicted body of `body` to `out`. `p1` (and `p2`, when known) are the previous
/// messages' bodies, of `body`'s length; `units` cuts all three. `scratch` holds the residuals.
pub(crate) fn write(
    units: &Units,
    p1: &[u8],
    p2: Option<&[u8]>,
    body: &[u8],
    scratch: &mut Vec<u64>,
    out: &mut Vec<u8>,
) {
    scratch.clear();
    scratch.extend(units.wide.iter().map(|&at| {
        let at = at as usize;
        zigzag(word(body, at).wrapping_sub(predict(p1, p2, at)))
    }));
    for pair in scratch.chunks(2) {
        let hi = pair.get(1).map_or(0, |r| width(*r));
        out.push((width(pair[0]) | hi << 4) as u8);
    }
    // Each residual is stored as a whole 8-byte word and the end moved on by its width: a copy
    // of a variable width is a call to memmove per word (3% of the writer thread). The
    // slack of the last word is cut off below.
    let mut end = out.len();
    out.resize(end + 8 * scratch.len() + 8, 0);
    for r in scratch.iter() {
        out[end..end + 8].copy_from_slice(&r.to_le_bytes());
        end += width(*r);
    }
    out.truncate(end);
    out.extend(
        units
            .single
            .iter()
            .map(|&at| body[at as usize] ^ p1[at as usize]),
    );
}

/// The little-endian number in the first `n` (≤ 8, ≤ `bytes.len()`) bytes of `bytes`: one
/// 8-byte load and a mask where 8 bytes are there (a copy of `n` bytes is a call to memmove,
/// which was a tenth of a replay's time).
fn low_bytes(bytes: &[u8], n: usize) -> u64 {
    if let Some(eight) = bytes.first_chunk::<8>() {
        let mask = if n == 8 {
            u64::MAX
        } else {
            (1u64 << (8 * n)) - 1
        };
        return u64::from_le_bytes(*eight) & mask;
    }
    let mut r = [0u8; 8];
    r[..n].copy_from_slice(&bytes[..n]);
    u64::from_le_bytes(r)
}

/// Rebuilds into `out` the body that [`write`] turned into `data`, from the same `p1`, `p2`
/// and `units`; the error says what is wrong with the bytes.
pub(crate) fn read(
    units: &Units,
    p1: &[u8],
    p2: Option<&[u8]>,
    data: &[u8],
    out: &mut Vec<u8>,
) -> Result<(), String> {
    let wide = units.wide.len();
    let (widths, mut rest) = data
        .split_at_checked(wide.div_ceil(2))
        .ok_or("a predicted body shorter than its widths")?;
    out.clear();
    out.extend_from_slice(p1);
    for (i, &at) in units.wide.iter().enumerate() {
        let n = usize::from(widths[i / 2] >> (4 * (i % 2)) & 15);
        if n > 8 || n > rest.len() {
            return Err(format!(
                "residual {i} of a predicted body: {n} bytes, {} left",
                rest.len()
            ));
        }
        let r = low_bytes(rest, n);
        rest = &rest[n..];
        let at = at as usize;
        let w = predict(p1, p2, at).wrapping_add(unzigzag(r));
        out[at..at + 8].copy_from_slice(&w.to_le_bytes());
    }
    if rest.len() != units.single.len() {
        return Err(format!(
            "a predicted body ends with {} single bytes where its layout has {}",
            rest.len(),
            units.single.len()
        ));
    }
    for (&at, x) in units.single.iter().zip(rest) {
        out[at as usize] ^= x;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(layout: &[u32], p1: &[u8], p2: Option<&[u8]>, body: &[u8]) -> Vec<u8> {
        let mut u = Units::default();
        units(layout, &mut u);
        let (mut s, mut enc, mut dec) = (Vec::new(), Vec::new(), Vec::new());
        write(&u, p1, p2, body, &mut s, &mut enc);
        read(&u, p1, p2, &enc, &mut dec).unwrap();
        assert_eq!(dec, body);
        enc
    }

    #[test]
    fn zigzag_is_its_own_inverse_at_the_edges() {
        for d in [0u64, 1, u64::MAX, 1 << 63, (1 << 63) - 1, 12345] {
            assert_eq!(unzigzag(zigzag(d)), d, "{d}");
        }
    }

    #[test]
    fn a_linear_float_takes_a_byte_or_two() {
        let f = |x: f64| x.to_le_bytes();
        let (p2, p1, b) = (f(0.5), f(0.5 + 1e-9), f(0.5 + 2e-9));
        // Bits of equally spaced floats of one exponent are equally spaced to within rounding:
        // the width byte and at most one byte of residual.
        let enc = round_trip(&[8], &p1, Some(&p2), &b);
        assert!(enc.len() <= 2, "{enc:?}");
        // Without the older message the step itself is the residual (1e-9 of 0.5 is ≈ 9·10⁶
        // ulp: 24 bits, 25 with the sign, in 4 bytes).
        let enc = round_trip(&[8], &p1, None, &b);
        assert_eq!(enc.len(), 1 + 4, "{enc:?}");
    }

    #[test]
    fn any_bytes_round_trip_whatever_the_cut() {
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            rng
        };
        for layout in [vec![8, 1, 4, 16, 3], vec![1; 29], vec![24, 5]] {
            let n: u32 = layout.iter().sum();
            let mut bytes = || (0..n).map(|_| next() as u8).collect::<Vec<u8>>();
            let (p2, p1, b) = (bytes(), bytes(), bytes());
            round_trip(&layout, &p1, Some(&p2), &b);
            round_trip(&layout, &p1, None, &b);
        }
    }

    #[test]
    fn a_cut_or_lengthened_body_is_an_error() {
        let mut u = Units::default();
        units(&[8, 2], &mut u);
        let (p1, mut b) = ([7u8; 10], [7u8; 10]);
        b[0] = 200;
        b[9] = 1;
        let (mut s, mut enc, mut out) = (Vec::new(), Vec::new(), Vec::new());
        write(&u, &p1, None, &b, &mut s, &mut enc);
        for cut in 0..enc.len() {
            assert!(read(&u, &p1, None, &enc[..cut], &mut out).is_err(), "{cut}");
        }
        let mut longer = enc.clone();
        longer.push(0);
        assert!(read(&u, &p1, None, &longer, &mut out).is_err());
        let mut wide = enc.clone();
        wide[0] = 9;
        assert!(read(&u, &p1, None, &wide, &mut out).is_err());
    }
}
