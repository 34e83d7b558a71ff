//! OpenEXR's ZIP and ZIPS block compression: the bytes of a block (little-endian
//! samples, line after line, channel after channel) are split into even and odd
//! bytes, replaced by their differences (+128), and zlib-compressed.
//!
//! Written here rather than through the `exr` crate's compressor so that the
//! deflate behind it can be chosen: zlib-rs (through `flate2`) at its default level
//! ([`ZipLevel::DEFAULT`]) compresses our passes 2–3× faster than the crate's
//! miniz_oxide at level 4, for files a few percent larger (figures in README, "EXR
//! overhead").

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
    let level = flate2::Compression::new(u32::from(level.get()));
    let mut encoder = flate2::write::ZlibEncoder::new(Vec::with_capacity(raw.len() / 4), level);
    // The predicted bytes go to the encoder a chunk at a time through one small buffer
    // rather than a second block-sized one, zeroed and written first (assignment4: 2.5 %
    // fewer instructions, README "EXR overhead"); the deflate stream does not depend on
    // how its input is cut. Writing into a Vec cannot fail.
    let mut chunk = [0u8; PREDICTED_CHUNK];
    predicted_in_chunks(&split(raw), &mut chunk, |bytes| encoder.write_all(bytes).ok())?;
    let compressed = encoder.finish().ok()?;
    (compressed.len() < raw.len()).then_some(compressed)
}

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
fn split(raw: &[u8]) -> Vec<u8> {
    let mut split = vec![0u8; raw.len()];
    let (even, odd) = split.split_at_mut(raw.len().div_ceil(2));
    let done = split_pairs(raw, even, odd);
    // An odd length's last byte is an even one.
    for (i, &byte) in raw[2 * done..].iter().enumerate() {
        if i % 2 == 0 { even[done + i / 2] = byte } else { odd[done + i / 2] = byte }
    }
    split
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
mod tests {
    use super::*;

    /// The exr crate's decompressor (zune-inflate and the inverse predictor)
    /// reads what we write: an independent check of the format.
    fn exr_decompresses(raw: &[u8], compressed: Vec<u8>, width: usize, lines: usize) -> Vec<u8> {
        use exr::meta::attribute::{ChannelDescription, SampleType, Text};
        use exr::prelude::*;
        let channel = ChannelDescription {
            name: Text::from("Y"),
            sample_type: SampleType::F32,
            quantize_linearly: false,
            sampling: Vec2(1, 1),
        };
        let header = exr::meta::header::Header::new(Text::from("p"), Vec2(width, lines), smallvec_of(channel))
            .with_encoding(Compression::ZIP16, exr::meta::BlockDescription::ScanLines, LineOrder::Increasing);
        let bounds = IntegerBounds::new(Vec2(0, 0), Vec2(width, lines));
        let out = Compression::ZIP16.decompress_image_section_from_le(&header, compressed, bounds, true).unwrap();
        assert_eq!(out.len(), raw.len());
        out
    }

    fn smallvec_of(
        c: exr::meta::attribute::ChannelDescription,
    ) -> exr::prelude::SmallVec<[exr::meta::attribute::ChannelDescription; 5]> {
        let mut v = exr::prelude::SmallVec::new();
        v.push(c);
        v
    }

    #[test]
    fn the_exr_crate_reads_our_zip_blocks_back() {
        // A small block, and one the size of four channels of a 4K-wide block (983 KB),
        // which the compressor takes in many pieces.
        for (width, lines) in [(37, 16), (4 * 3840, 16)] {
            reads_back(width, lines);
        }
    }

    fn reads_back(width: usize, lines: usize) {
        let raw: Vec<u8> = (0..width * lines).flat_map(|i| ((i % 53) as f32 * 0.125).to_le_bytes()).collect();
        let compressed = compress(&raw, ZipLevel::DEFAULT).expect("a smooth ramp compresses");
        assert!(compressed.len() < raw.len() / 2);
        assert_eq!(exr_decompresses(&raw, compressed, width, lines), raw);
    }

    #[test]
    fn every_zip_level_is_read_back_and_the_higher_ones_are_no_larger() {
        // Noise in the low bytes over a ramp: something for the levels to differ on.
        let (width, lines) = (640, 16);
        let mut state = 0x853c_49e6_748f_ea9bu64;
        let raw: Vec<u8> = (0..width * lines)
            .flat_map(|i| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                ((i / 7) as f32 * 0.01 + (state % 8) as f32 * 1e-6).to_le_bytes()
            })
            .collect();
        let sizes: Vec<usize> = ZipLevel::RANGE
            .map(|level| {
                let compressed = compress(&raw, ZipLevel::new(level).unwrap()).expect("compressible");
                let size = compressed.len();
                assert_eq!(exr_decompresses(&raw, compressed, width, lines), raw, "level {level}");
                size
            })
            .collect();
        println!("block of {} bytes, levels 1-9: {sizes:?}", raw.len());
        assert!(sizes[8] < sizes[0], "level 9 ({}) is not smaller than level 1 ({})", sizes[8], sizes[0]);
        assert!(sizes[8] <= sizes[1] && sizes[5] <= sizes[1], "levels 6 and 9 against 2: {sizes:?}");
        assert_eq!(ZipLevel::new(0), None);
        assert_eq!(ZipLevel::new(10), None);
        assert_eq!(ZipLevel::default(), ZipLevel::DEFAULT);
    }

    /// The split and predictor, written to vectorise, against their definition, for
    /// even and odd lengths.
    #[test]
    fn the_predictor_is_the_formats_definition() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for len in (0..200usize).chain([1021, 4096, 4099, PREDICTED_CHUNK + 37, 2 * PREDICTED_CHUNK]) {
            let raw: Vec<u8> = (0..len)
                .map(|i| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    // Noise, runs of 0x00 and 0xFF, and a ramp, so that every byte value meets
                    // every other in the differences and in the 16-byte split.
                    match i / 37 % 3 {
                        0 => state as u8,
                        1 => 0xFF * (i / 5 % 2) as u8,
                        _ => (i * 37 % 251) as u8 ^ 0x5a,
                    }
                })
                .collect();
            let split: Vec<u8> = raw.iter().step_by(2).chain(raw.iter().skip(1).step_by(2)).copied().collect();
            let mut expected = split.clone();
            for i in (1..len).rev() {
                expected[i] = split[i].wrapping_sub(split[i - 1]).wrapping_add(128);
            }
            assert_eq!(predicted(&raw), expected, "length {len}");
            // In pieces, as the compressor takes them, whatever their size.
            for piece in [1, 15, 16, 17, 1000, PREDICTED_CHUNK] {
                let mut joined = Vec::with_capacity(len);
                let mut buffer = vec![0u8; piece];
                predicted_in_chunks(&split, &mut buffer, |bytes| {
                    joined.extend_from_slice(bytes);
                    Some(())
                });
                assert_eq!(joined, expected, "length {len} in pieces of {piece}");
            }
        }
    }

    #[test]
    fn incompressible_or_empty_blocks_are_stored_raw() {
        let mut state = 0x9e3779b97f4a7c15u64;
        let noise: Vec<u8> = (0..4096)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state as u8
            })
            .collect();
        assert_eq!(compress(&noise, ZipLevel::DEFAULT), None);
        assert_eq!(compress(&[], ZipLevel::DEFAULT), None);
    }
}
