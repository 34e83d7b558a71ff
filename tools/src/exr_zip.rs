//! OpenEXR's ZIP and ZIPS block compression: the bytes of a block (little-endian
//! samples, line after line, channel after channel) are split into even and odd
//! bytes, replaced by their differences (+128), and zlib-compressed.
//!
//! Written here rather than through the `exr` crate's compressor so that the
//! deflate behind it can be chosen: zlib-rs (through `flate2`) at its default level
//! ([`ZipLevel::DEFAULT`]) compresses our passes 2–3× faster than the crate's
//! miniz_oxide at level 4, for files a few percent larger (figures in README, "EXR
//! overhead").

use flate2::write::ZlibEncoder;
use std::io::Write as _;

/// A zlib level for ZIP and ZIPS blocks, 1 (fastest) to 9 (smallest); the default is
/// [`ZipLevel::DEFAULT`]. Any level's blocks are ordinary zlib streams, read by every
/// OpenEXR reader; the level changes only the time spent and the files' size (README,
/// "EXR overhead"; `configs/assignment4.toml`, whole process: level 1 −10 % CPU for
/// files 12 % larger than the default's, level 6 +38 % CPU for files 6 % smaller).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZipLevel(u8);

impl ZipLevel {
    /// Level 2: zlib-rs's fast strategy, 2–3× the speed of the `exr` crate's level 4
    /// for files a few per cent larger.
    pub const DEFAULT: ZipLevel = ZipLevel(2);
    /// The levels there are.
    pub const RANGE: std::ops::RangeInclusive<u8> = 1..=9;

    /// The level `level`, if it is one of [`ZipLevel::RANGE`].
    pub fn new(level: u8) -> Option<ZipLevel> {
        Self::RANGE.contains(&level).then_some(ZipLevel(level))
    }

    /// The level as a number.
    pub fn get(self) -> u8 {
        self.0
    }
}

impl Default for ZipLevel {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The predictor-and-deflate form of `raw` at zlib level `level`, or `None` when it is
/// not smaller (the format then stores the block raw).
pub(crate) fn compress(raw: &[u8], level: ZipLevel) -> Option<Vec<u8>> {
    if raw.is_empty() {
        return None;
    }
    SCRATCH.with_borrow_mut(|scratch| {
        let Scratch { split, encoder } = scratch;
        split_into(raw, split);
        let encoder = match encoder {
            Some((made_for, encoder)) if *made_for == level => encoder,
            slot => {
                let fresh = ZlibEncoder::new(Vec::new(), flate2::Compression::new(u32::from(level.get())));
                &mut slot.insert((level, fresh)).1
            }
        };
        *encoder.get_mut() = Vec::with_capacity(raw.len() / 4);
        // The predicted bytes go to the encoder a chunk at a time through one small buffer
        // rather than a second block-sized one, zeroed and written first (assignment4: 2.5 %
        // fewer instructions, README "EXR overhead"). At the default level the deflate
        // stream does not depend on how its input is cut; at some others (1, 5 and 6)
        // zlib-rs's does, but the pieces depend only on the block, so the bytes do too.
        // Writing into a Vec cannot fail.
        let mut chunk = [0u8; PREDICTED_CHUNK];
        let written = predicted_in_chunks(split, &mut chunk, |bytes| encoder.write_all(bytes).ok());
        // Finishes this block's stream and leaves the encoder as a new one, whatever happened.
        let compressed = encoder.reset(Vec::new()).ok();
        if split.capacity() > KEPT_SPLIT_BYTES {
            *split = Vec::new();
        }
        written?;
        compressed.filter(|c| c.len() < raw.len())
    })
}

/// What compressing a block needs besides its bytes, kept by each thread from block to
/// block: made afresh for each block, the split buffer (zeroed, then overwritten) and
/// the deflate state (allocated and cleared) were 4 % of assignment4's instructions.
/// A reset encoder writes the bytes of a new one.
#[derive(Default)]
struct Scratch {
    split: Vec<u8>,
    encoder: Option<(ZipLevel, ZlibEncoder<Vec<u8>>)>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::default();
}

/// Split buffers bigger than this are not kept after their block: a 4K all-pass block
/// is 14 MB, which a thread should not hold once the file is written.
const KEPT_SPLIT_BYTES: usize = 4 << 20;

/// Bytes of predicted output handed to the encoder at a time (on the stack).
const PREDICTED_CHUNK: usize = 16 * 1024;

/// The even bytes of `raw`, then its odd ones, each replaced by its difference from
/// the byte before it, + 128 (the first kept as is): OpenEXR's ZIP predictor.
#[cfg(test)]
fn predicted(raw: &[u8]) -> Vec<u8> {
    let split = split(raw);
    let mut predicted = vec![0u8; raw.len()];
    predict(&split, 0, &mut predicted);
    predicted
}

/// The predicted bytes of the split bytes `split`, handed to `sink` in pieces of at most
/// `buffer.len()` (made in `buffer`, which must not be empty), in order; stops at the
/// first `None` from `sink`.
fn predicted_in_chunks(split: &[u8], buffer: &mut [u8], mut sink: impl FnMut(&[u8]) -> Option<()>) -> Option<()> {
    let step = buffer.len().max(1);
    let mut start = 0;
    while start < split.len() {
        let end = (start + step).min(split.len());
        let Some(out) = buffer.get_mut(..end - start) else { break };
        predict(split, start, out);
        sink(out)?;
        start = end;
    }
    Some(())
}

/// The even bytes of `raw`, then its odd ones.
#[cfg(test)]
fn split(raw: &[u8]) -> Vec<u8> {
    let mut split = Vec::new();
    split_into(raw, &mut split);
    split
}

/// Makes `split` the even bytes of `raw`, then its odd ones. Every byte is written, so
/// a reused buffer is only zeroed where it grows.
fn split_into(raw: &[u8], split: &mut Vec<u8>) {
    split.resize(raw.len(), 0);
    let (even, odd) = split.split_at_mut(raw.len().div_ceil(2));
    let done = split_pairs(raw, even, odd);
    // An odd length's last byte is an even one.
    for (i, &byte) in raw[2 * done..].iter().enumerate() {
        if i % 2 == 0 { even[done + i / 2] = byte } else { odd[done + i / 2] = byte }
    }
}

/// The predicted bytes `start..start + out.len()` of `split` (the split bytes): each
/// one's difference from the byte before it, + 128, and the first byte as it is.
fn predict(split: &[u8], start: usize, out: &mut [u8]) {
    let end = start + out.len();
    let mut from = start;
    if start == 0 {
        let (Some(first), Some(&byte)) = (out.first_mut(), split.first()) else { return };
        *first = byte;
        from = 1;
    }
    let done = from + differences(&split[from..end], &split[from - 1..end - 1], &mut out[from - start..]);
    for i in done..end {
        out[i - start] = split[i].wrapping_sub(split[i - 1]).wrapping_add(128);
    }
}

// Both passes are written with SSE2 (every x86-64 CPU has it) through `safe_arch`, as
// this crate has no unsafe code: byte by byte neither pass vectorised (the split went
// through 64-bit words, 4 instructions a byte with the differences; these take about
// 0.3), and the bytes are integer operations, the same on every CPU. Other targets
// take the byte loops, which give the same bytes.

/// Writes the even and odd bytes of `raw`'s leading whole 32-byte chunks into `even`
/// and `odd`; returns how many of each it wrote.
#[cfg(target_arch = "x86_64")]
fn split_pairs(raw: &[u8], even: &mut [u8], odd: &mut [u8]) -> usize {
    use safe_arch::{bitand_m128i, load_unaligned_m128i, pack_i16_to_u8_m128i, set_splat_i16_m128i};
    use safe_arch::{shr_imm_u16_m128i, store_unaligned_m128i};
    let low_bytes = set_splat_i16_m128i(0x00FF);
    let (chunks, _) = raw.as_chunks::<16>();
    let (even16, _) = even.as_chunks_mut::<16>();
    let (odd16, _) = odd.as_chunks_mut::<16>();
    let mut written = 0;
    for ((pair, e), o) in chunks.chunks_exact(2).zip(even16).zip(odd16) {
        let (a, b) = (load_unaligned_m128i(&pair[0]), load_unaligned_m128i(&pair[1]));
        // Each 16-bit lane holds an even byte (low) and an odd one (high); packing the
        // lanes, each in 0..=255, to bytes keeps them in order.
        let evens = pack_i16_to_u8_m128i(bitand_m128i(a, low_bytes), bitand_m128i(b, low_bytes));
        let odds = pack_i16_to_u8_m128i(shr_imm_u16_m128i::<8>(a), shr_imm_u16_m128i::<8>(b));
        store_unaligned_m128i(e, evens);
        store_unaligned_m128i(o, odds);
        written += 16;
    }
    written
}

#[cfg(not(target_arch = "x86_64"))]
fn split_pairs(_raw: &[u8], _even: &mut [u8], _odd: &mut [u8]) -> usize {
    0
}

/// `out[i] = current[i] − previous[i] + 128` for the leading whole 16-byte chunks of
/// the three (of equal length); returns how many it wrote.
#[cfg(target_arch = "x86_64")]
fn differences(current: &[u8], previous: &[u8], out: &mut [u8]) -> usize {
    use safe_arch::{bitxor_m128i, load_unaligned_m128i, set_splat_i8_m128i, store_unaligned_m128i, sub_i8_m128i};
    // + 128 modulo 256 flips the top bit.
    let top_bit = set_splat_i8_m128i(i8::MIN);
    let (current16, _) = current.as_chunks::<16>();
    let (previous16, _) = previous.as_chunks::<16>();
    let (out16, _) = out.as_chunks_mut::<16>();
    let mut written = 0;
    for ((c, p), o) in current16.iter().zip(previous16).zip(out16) {
        let delta = sub_i8_m128i(load_unaligned_m128i(c), load_unaligned_m128i(p));
        store_unaligned_m128i(o, bitxor_m128i(delta, top_bit));
        written += 16;
    }
    written
}

#[cfg(not(target_arch = "x86_64"))]
fn differences(_current: &[u8], _previous: &[u8], _out: &mut [u8]) -> usize {
    0
}

#[cfg(test)]
mod tests;
