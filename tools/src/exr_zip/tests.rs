//! The ZIP blocks against the exr crate's reader, the format's predictor, the levels,
//! and a thread's kept encoder against fresh ones.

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

/// What a fresh encoder makes of `raw`, its predicted bytes written in pieces of
/// `piece` bytes: the bytes the thread's kept one must give.
fn fresh(raw: &[u8], level: ZipLevel, piece: usize) -> Option<Vec<u8>> {
    let mut encoder = ZlibEncoder::new(Vec::new(), flate2::Compression::new(u32::from(level.get())));
    for bytes in predicted(raw).chunks(piece) {
        encoder.write_all(bytes).unwrap();
    }
    Some(encoder.finish().unwrap()).filter(|c| c.len() < raw.len())
}

#[test]
fn a_threads_kept_encoder_and_buffer_give_the_bytes_of_fresh_ones() {
    // Blocks one after the other on one thread, as a worker takes them: different
    // sizes (a smaller after a larger, whose split bytes stay in the buffer's tail),
    // an odd length, levels changing and coming back, one incompressible block in
    // between, and one bigger than the buffer kept (which is then dropped).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut block = |n: usize, noise: u32| -> Vec<u8> {
        (0..n)
            .flat_map(|i| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                ((i % 97) as f32 * 0.5 + (state % u64::from(noise.max(1))) as f32 * 1e-3).to_le_bytes()
            })
            .collect()
    };
    let (big, small, odd) = (block(40_000, 7), block(3_000, 50), block(501, 3));
    let odd = odd[..odd.len() - 1].to_vec();
    let noise: Vec<u8> = block(2_000, u32::MAX).iter().map(|b| b.wrapping_mul(167)).collect();
    let huge = block(KEPT_SPLIT_BYTES / 4 + 1, 5);
    let (two, one, six) = (ZipLevel::DEFAULT, ZipLevel::new(1).unwrap(), ZipLevel::new(6).unwrap());
    let order = [
        (&big, two),
        (&small, two),
        (&odd, two),
        (&noise, two),
        (&small, one),
        (&big, six),
        (&small, two),
        (&huge, two),
        (&big, two),
    ];
    let mut compressed = 0;
    for (i, (raw, level)) in order.into_iter().enumerate() {
        let got = compress(raw, level);
        assert!(
            got == fresh(raw, level, PREDICTED_CHUNK),
            "block {i} ({} bytes, level {}) differs from a fresh encoder's",
            raw.len(),
            level.get()
        );
        compressed += usize::from(got.is_some());
    }
    assert_eq!(compressed, order.len() - 1, "all but the noise compress");
    SCRATCH.with_borrow(|s| assert!(s.split.capacity() <= KEPT_SPLIT_BYTES, "the huge block's buffer was kept"));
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
