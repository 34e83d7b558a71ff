//! Writing OpenEXR: scanline files, one part by default (see
//! `shared/docs/pipeline.md`: multi-part files break viewers and FLIP), ZIP in
//! 16-scanline blocks, increasing line order, Rec.709 chromaticities.
//!
//! The file is assembled here (header, offset table, chunks) and each block is
//! compressed by the `exr` crate's compressors, so that the header says exactly
//! what we mean (see [`crate::exr_header`]) and blocks can be compressed
//! independently. Single-part files carry no `name`, `type` or `chunkCount`;
//! multi-part files have one part per layer, named after the layer (`rgba` for
//! the top level), channels keeping their full names, as OpenEXR's
//! `SplitChannels` and its multi-part sample files do.

use exr::meta::attribute::{ChannelDescription, SampleType as ExrSampleType, Text};
use exr::meta::header::Header;
use exr::prelude::{Compression, IntegerBounds, LineOrder, Vec2, f16};
use half::slice::HalfFloatSliceExt as _;

use crate::exr_header::{ExrValue, HeaderBytes, check_name};
use crate::exr_zip::ZipLevel;
use crate::image::{Image, SampleType};

/// How `write_exr` stores an image.
#[derive(Debug, Clone, Default)]
pub struct ExrOptions {
    /// Store every channel as 32-bit float (otherwise half stays half, 8- and
    /// 16-bit integer channels become float so they stay exact).
    pub all_float: bool,
    /// One part per layer instead of one part with dotted names (opt-in).
    pub multi_part: bool,
    /// Attributes to add to every part's header, e.g.
    /// `("raytracer/bounces", ExrValue::Int(5))`; `software` replaces the
    /// standard attribute (default `imgtool`). A later entry of the same name
    /// replaces an earlier one. Header bytes do not depend on this order.
    pub attributes: Vec<(String, ExrValue)>,
    /// Lossless compression (default ZIP in 16-scanline blocks).
    pub compression: ExrCompression,
    /// The zlib level of ZIP and ZIPS blocks (ignored by the other compressions).
    pub zip_level: ZipLevel,
}

/// The lossless compressions we write; never DWAA/DWAB or B44, which are lossy and
/// would make references inexact.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExrCompression {
    /// Uncompressed.
    None,
    /// Run-length.
    Rle,
    /// zlib, one scanline per block.
    Zips,
    /// zlib, 16 scanlines per block.
    #[default]
    Zip,
    /// Wavelet.
    Piz,
}

impl ExrCompression {
    fn exr(self) -> Compression {
        match self {
            Self::None => Compression::Uncompressed,
            Self::Rle => Compression::RLE,
            Self::Zips => Compression::ZIP1,
            Self::Zip => Compression::ZIP16,
            Self::Piz => Compression::PIZ,
        }
    }

    /// The `compression` attribute's byte.
    fn code(self) -> u8 {
        match self {
            Self::None => 0,
            Self::Rle => 1,
            Self::Zips => 2,
            Self::Zip => 3,
            Self::Piz => 4,
        }
    }

    /// Scanlines per block, fixed by the format for each compression.
    pub fn lines_per_block(self) -> usize {
        match self {
            Self::None | Self::Rle | Self::Zips => 1,
            Self::Zip => 16,
            Self::Piz => 32,
        }
    }
}

/// How one channel is stored in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExrSample {
    /// 32-bit unsigned integer (ids); values are cast, saturating.
    Uint,
    /// Half float; finite values beyond ±65504 become ±infinity.
    Half,
    /// Half float with finite values beyond ±65504 stored as ±65504 (what a
    /// renderer wants: a very bright pixel stays finite).
    HalfClamped,
    /// 32-bit float.
    Float,
}

impl ExrSample {
    pub(crate) fn of(sample_type: SampleType, all_float: bool) -> Self {
        match sample_type {
            SampleType::F16 if !all_float => Self::Half,
            SampleType::U32 if !all_float => Self::Uint,
            _ => Self::Float,
        }
    }

    fn code(self) -> i32 {
        match self {
            Self::Uint => 0,
            Self::Half | Self::HalfClamped => 1,
            Self::Float => 2,
        }
    }

    pub(crate) fn bytes(self) -> usize {
        if matches!(self, Self::Half | Self::HalfClamped) { 2 } else { 4 }
    }
}

/// A channel of a part: its full name, storage, and the image channel it comes from.
#[derive(Debug, Clone)]
pub(crate) struct PartChannel {
    pub name: String,
    pub stored: ExrSample,
    pub source: usize,
}

/// One part: its name (multi-part only) and channels in the name order the
/// format requires.
#[derive(Debug, Clone)]
pub(crate) struct Part {
    pub name: Option<String>,
    pub channels: Vec<PartChannel>,
}

/// Everything about a file except its pixels.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub width: usize,
    pub height: usize,
    pub parts: Vec<Part>,
    pub compression: ExrCompression,
    zip_level: ZipLevel,
    attributes: Vec<(String, ExrValue)>,
}

impl Layout {
    /// The parts and channels `image` becomes under `options`.
    pub fn new(image: &Image, options: &ExrOptions) -> Result<Self, String> {
        let channels: Vec<(String, ExrSample)> =
            image.channels.iter().map(|c| (c.name.clone(), ExrSample::of(c.sample_type, options.all_float))).collect();
        Self::from_channels(image.width, image.height, &channels, options)
    }

    /// The parts of a `width × height` file of these channels (name, storage);
    /// each part channel's `source` is its index in `channels`.
    pub fn from_channels(
        width: usize,
        height: usize,
        channels: &[(String, ExrSample)],
        options: &ExrOptions,
    ) -> Result<Self, String> {
        if channels.is_empty() {
            return Err("no channels to write".to_string());
        }
        if width == 0 || height == 0 || i32::try_from(width.max(height)).is_err() {
            return Err(format!("cannot store a {width}x{height} image"));
        }
        let channel = |i: usize| PartChannel { name: channels[i].0.clone(), stored: channels[i].1, source: i };
        let layer = |i: usize| crate::image::split_name(&channels[i].0).0;
        let mut parts: Vec<Part> = if options.multi_part {
            let mut layers: Vec<&str> = Vec::new();
            for i in 0..channels.len() {
                if !layers.contains(&layer(i)) {
                    layers.push(layer(i));
                }
            }
            let part = |l: &&str| Part {
                name: Some(if l.is_empty() { "rgba".to_string() } else { l.to_string() }),
                channels: (0..channels.len()).filter(|&i| layer(i) == *l).map(channel).collect(),
            };
            layers.iter().map(part).collect()
        } else {
            vec![Part { name: None, channels: (0..channels.len()).map(channel).collect() }]
        };
        for part in &mut parts {
            part.channels.sort_by(|a, b| a.name.as_bytes().cmp(b.name.as_bytes()));
            for pair in part.channels.windows(2) {
                if pair[0].name == pair[1].name {
                    return Err(format!("channel `{}` appears twice", pair[0].name));
                }
            }
            for c in &part.channels {
                check_name("channel", &c.name)?;
            }
            let line: usize = part.channels.iter().map(|c| c.stored.bytes() * width).sum();
            if line.saturating_mul(options.compression.lines_per_block()) > i32::MAX as usize / 2 {
                return Err(format!("a block of {width}-pixel lines would exceed the format's 2 GiB block size"));
            }
        }
        let mut attributes = options.attributes.clone();
        if !attributes.iter().any(|(k, _)| k == "software") {
            attributes.insert(0, ("software".to_string(), ExrValue::from("imgtool")));
        }
        Ok(Self { width, height, parts, compression: options.compression, zip_level: options.zip_level, attributes })
    }

    /// Blocks per part.
    pub fn chunks_per_part(&self) -> usize {
        self.height.div_ceil(self.compression.lines_per_block())
    }

    pub fn multi_part(&self) -> bool {
        self.parts.len() > 1
    }

    /// The magic number, version field and every header.
    pub fn header_bytes(&self) -> Result<Vec<u8>, String> {
        let mut headers = Vec::new();
        let mut long_names = false;
        for part in &self.parts {
            let header = self.part_header(part)?;
            long_names |= header.has_long_names() || part.channels.iter().any(|c| c.name.len() > 31);
            headers.push(header.finish());
        }
        let mut version: u32 = 2;
        if long_names {
            version |= 0x400;
        }
        if self.multi_part() {
            version |= 0x1000;
        }
        let mut out = vec![0x76, 0x2f, 0x31, 0x01];
        out.extend_from_slice(&version.to_le_bytes());
        for header in headers {
            out.extend(header);
        }
        if self.multi_part() {
            out.push(0);
        }
        Ok(out)
    }

    fn part_header(&self, part: &Part) -> Result<HeaderBytes, String> {
        let mut h = HeaderBytes::default();
        for (name, value) in &self.attributes {
            h.push_value(name, value)?;
        }
        let (w, h_px) = (self.width as i32, self.height as i32);
        let window: Vec<u8> = [0, 0, w - 1, h_px - 1].iter().flat_map(|v: &i32| v.to_le_bytes()).collect();
        h.push("channels", "chlist", channel_list(&part.channels));
        h.push("compression", "compression", vec![self.compression.code()]);
        h.push("dataWindow", "box2i", window.clone());
        h.push("displayWindow", "box2i", window);
        h.push("lineOrder", "lineOrder", vec![0]);
        h.push("pixelAspectRatio", "float", 1f32.to_le_bytes().to_vec());
        h.push("screenWindowCenter", "v2f", [0f32, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect());
        h.push("screenWindowWidth", "float", 1f32.to_le_bytes().to_vec());
        h.push("chromaticities", "chromaticities", REC709.iter().flat_map(|v| v.to_le_bytes()).collect());
        if let Some(name) = &part.name {
            h.push_value("name", &ExrValue::Text(name.clone()))?;
            h.push("type", "string", b"scanlineimage".to_vec());
            h.push("chunkCount", "int", (self.chunks_per_part() as i32).to_le_bytes().to_vec());
        }
        Ok(h)
    }

    /// The `exr` crate's header for part `p`, which its compressors read.
    pub fn exr_header(&self, p: usize) -> Header {
        let channels = self.parts[p]
            .channels
            .iter()
            .map(|c| ChannelDescription {
                name: Text::from_slice_unchecked(c.name.as_bytes()),
                sample_type: match c.stored {
                    ExrSample::Uint => ExrSampleType::U32,
                    ExrSample::Half | ExrSample::HalfClamped => ExrSampleType::F16,
                    ExrSample::Float => ExrSampleType::F32,
                },
                quantize_linearly: false,
                sampling: Vec2(1, 1),
            })
            .collect();
        Header::new(Text::from("part"), Vec2(self.width, self.height), channels).with_encoding(
            self.compression.exr(),
            exr::meta::BlockDescription::ScanLines,
            LineOrder::Increasing,
        )
    }

    /// First and one-past-last line of block `b`.
    pub fn block_lines(&self, b: usize) -> (usize, usize) {
        let n = self.compression.lines_per_block();
        (b * n, ((b + 1) * n).min(self.height))
    }

    /// Compresses one part's raw block `b` as the file stores it. ZIP is ours
    /// (see [`crate::exr_zip`]); the other compressions are the `exr` crate's.
    pub fn compress(&self, header: &Header, b: usize, raw: Vec<u8>) -> Result<Vec<u8>, String> {
        match self.compression {
            ExrCompression::None => Ok(raw),
            ExrCompression::Zip | ExrCompression::Zips => {
                Ok(crate::exr_zip::compress(&raw, self.zip_level).unwrap_or(raw))
            }
            ExrCompression::Rle | ExrCompression::Piz => {
                let (y0, y1) = self.block_lines(b);
                let bounds = IntegerBounds::new(Vec2(0, y0 as i32), Vec2(self.width, y1 - y0));
                self.compression.exr().compress_image_section_to_le(header, raw, bounds).map_err(|e| e.to_string())
            }
        }
    }

    /// Bytes of one line of part `p`.
    pub fn line_bytes(&self, p: usize) -> usize {
        self.parts[p].channels.iter().map(|c| c.stored.bytes() * self.width).sum()
    }
}

// The `exr` crate's compressors take native-endian blocks; ours are little-endian.
#[cfg(target_endian = "big")]
compile_error!("the EXR writer assumes a little-endian target");

/// Largest finite half.
const HALF_MAX: f32 = 65504.0;

/// Values converted to half at a time: enough for the conversion's 8-wide steps,
/// few enough to stay on the stack.
const HALF_CHUNK: usize = 64;

/// Writes one line of one channel into the start of `out`, little-endian, converted
/// to the stored type: component `component` of each pixel of `row`, whose pixels
/// are `stride` values each. Returns the bytes written. Halves are converted a chunk
/// at a time through `half`'s slice conversion (F16C when the CPU has it, 8 values
/// an instruction), which gives the bits of converting them one by one.
pub(crate) fn push_row(out: &mut [u8], row: &[f32], stride: usize, component: usize, sample: ExrSample) -> usize {
    let values = row.iter().skip(component).step_by(stride.max(1));
    let n = row.len() / stride.max(1);
    match sample {
        ExrSample::Half | ExrSample::HalfClamped => {
            let clamp = sample == ExrSample::HalfClamped;
            let (mut src, mut dst) = ([0.0f32; HALF_CHUNK], [f16::ZERO; HALF_CHUNK]);
            let mut values = values.copied();
            for bytes in out[..2 * n].chunks_mut(2 * HALF_CHUNK) {
                let m = bytes.len() / 2;
                src[..m]
                    .iter_mut()
                    .zip(&mut values)
                    .for_each(|(s, v)| *s = if clamp { v.clamp(-HALF_MAX, HALF_MAX) } else { v });
                dst[..m].convert_from_f32_slice(&src[..m]);
                bytes.chunks_exact_mut(2).zip(&dst[..m]).for_each(|(b, h)| b.copy_from_slice(&h.to_le_bytes()));
            }
            2 * n
        }
        ExrSample::Float => {
            out[..4 * n].chunks_exact_mut(4).zip(values).for_each(|(b, v)| b.copy_from_slice(&v.to_le_bytes()));
            4 * n
        }
        // Values came from u32 through f32; casting back saturates.
        ExrSample::Uint => {
            out[..4 * n]
                .chunks_exact_mut(4)
                .zip(values)
                .for_each(|(b, &v)| b.copy_from_slice(&(v as u32).to_le_bytes()));
            4 * n
        }
    }
}

/// The `chlist` attribute: per channel `name\0`, pixel type, pLinear 0 (values
/// are linear either way, and one rule for every channel keeps readers from
/// treating layers differently), three reserved bytes, sampling 1×1; then NUL.
fn channel_list(channels: &[PartChannel]) -> Vec<u8> {
    let mut out = Vec::new();
    for c in channels {
        out.extend_from_slice(c.name.as_bytes());
        out.push(0);
        out.extend_from_slice(&c.stored.code().to_le_bytes());
        out.extend_from_slice(&[0, 0, 0, 0]);
        out.extend_from_slice(&1i32.to_le_bytes());
        out.extend_from_slice(&1i32.to_le_bytes());
    }
    out.push(0);
    out
}

/// ITU-R BT.709 primaries and D65 white (red, green, blue, white as x, y), so
/// readers know the colours are linear Rec.709 (OIIO then reports linear colour).
const REC709: [f32; 8] = [0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290];

#[cfg(test)]
mod tests;
