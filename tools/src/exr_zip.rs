//! OpenEXR's ZIP and ZIPS block compression: the bytes of a block (little-endian
//! samples, line after line, channel after channel) are split into even and odd
//! bytes, replaced by their differences (+128), and zlib-compressed.
//!
//! Written here rather than through the `exr` crate's compressor so that the
//! deflate behind it can be chosen: zlib-rs (through `flate2`) at level
//! [`LEVEL`] compresses our passes 2–3× faster than the crate's miniz_oxide at
//! level 4, for files a few percent larger (figures in README, "EXR overhead").

use std::io::Write as _;

/// zlib level: 1 is zlib-rs's fastest (quick) strategy, 6 its default.
pub const LEVEL: u32 = 2;

/// The predictor-and-deflate form of `raw`, or `None` when it is not smaller
/// (the format then stores the block raw).
pub(crate) fn compress(raw: &[u8]) -> Option<Vec<u8>> {
    if raw.is_empty() {
        return None;
    }
    let predicted = predicted(raw);
    let mut encoder =
        flate2::write::ZlibEncoder::new(Vec::with_capacity(raw.len() / 4), flate2::Compression::new(LEVEL));
    // Writing into a Vec cannot fail.
    encoder.write_all(&predicted).ok()?;
    let compressed = encoder.finish().ok()?;
    (compressed.len() < raw.len()).then_some(compressed)
}

/// The even bytes of `raw`, then its odd ones, each replaced by its difference from
/// the byte before it, + 128 (the first kept as is): OpenEXR's ZIP predictor.
fn predicted(raw: &[u8]) -> Vec<u8> {
    // The split takes 16 bytes at a time as two words whose even (and odd) bytes are
    // gathered by shifts and masks: byte by byte it stays scalar (SSE2 has no cheap
    // deinterleave the compiler picks), and this crate has no unsafe intrinsics. An
    // odd length's last byte is an even one. The predictor is a shifted copy, which
    // the compiler vectorises.
    let mut split = vec![0u8; raw.len()];
    let (even, odd) = split.split_at_mut(raw.len().div_ceil(2));
    let blocks = raw.chunks_exact(16);
    let done = raw.len() / 16 * 8;
    let tail = blocks.remainder();
    for ((e, o), block) in even.chunks_exact_mut(8).zip(odd.chunks_exact_mut(8)).zip(blocks) {
        let lo = u64::from_le_bytes([block[0], block[1], block[2], block[3], block[4], block[5], block[6], block[7]]);
        let hi =
            u64::from_le_bytes([block[8], block[9], block[10], block[11], block[12], block[13], block[14], block[15]]);
        e.copy_from_slice(&(even_bytes(lo) | even_bytes(hi) << 32).to_le_bytes());
        o.copy_from_slice(&(even_bytes(lo >> 8) | even_bytes(hi >> 8) << 32).to_le_bytes());
    }
    for (i, &byte) in tail.iter().enumerate() {
        if i % 2 == 0 { even[done + i / 2] = byte } else { odd[done + i / 2] = byte }
    }
    let mut predicted = Vec::with_capacity(raw.len());
    predicted.extend(split.first());
    predicted.extend(split.windows(2).map(|w| w[1].wrapping_sub(w[0]).wrapping_add(128)));
    predicted
}

/// Bytes 0, 2, 4 and 6 of `word` (little-endian) as the low four bytes.
#[inline]
fn even_bytes(word: u64) -> u64 {
    let w = word & 0x00FF_00FF_00FF_00FF;
    let w = (w | w >> 8) & 0x0000_FFFF_0000_FFFF;
    (w | w >> 16) & 0xFFFF_FFFF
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
        let (width, lines) = (37, 16);
        let raw: Vec<u8> = (0..width * lines).flat_map(|i| ((i % 53) as f32 * 0.125).to_le_bytes()).collect();
        let compressed = compress(&raw).expect("a smooth ramp compresses");
        assert!(compressed.len() < raw.len() / 2);
        assert_eq!(exr_decompresses(&raw, compressed, width, lines), raw);
    }

    /// The split and predictor, written to vectorise, against their definition, for
    /// even and odd lengths.
    #[test]
    fn the_predictor_is_the_formats_definition() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for len in (0..200usize).chain([1021, 4096, 4099]) {
            let raw: Vec<u8> = (0..len)
                .map(|i| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    // Noise, runs of 0x00 and 0xFF, and a ramp, so that every byte value meets
                    // every other in the differences and in the word-wide split.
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
        assert_eq!(compress(&noise), None);
        assert_eq!(compress(&[]), None);
    }
}
