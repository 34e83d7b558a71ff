//! Any supported format to any other: OpenEXR keeps the linear values;
//! PNG and TGA go through a [`Tonemap`] (and, for passes other than beauty,
//! an optional [`Remap`] to make normals or depth viewable).

use std::path::Path;
use std::str::FromStr;

use crate::error::Error;
use crate::exr_stream::write_exr;
use crate::exr_write::ExrOptions;
use crate::image::{Format, Image};
use crate::ldr::{PngSpec, write_png_as, write_tga};
use crate::tonemap::{Tonemap, Transfer, curves};

/// How values of a non-colour pass are made viewable before tonemapping.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Remap {
    /// Values as they are (beauty and colour passes).
    #[default]
    None,
    /// Signed values (normals) as `(n + 1) / 2`.
    Signed,
    /// `|n|`, as the course's `-normals` wrote them.
    Abs,
    /// Depth from `near` (white) to `far` (black), as the course's `-depth`.
    Depth {
        /// Distance shown white.
        near: f32,
        /// Distance shown black.
        far: f32,
    },
}

impl Remap {
    /// One value remapped.
    pub fn apply(&self, v: f32) -> f32 {
        match *self {
            Self::None => v,
            Self::Signed => (v + 1.0) * 0.5,
            Self::Abs => v.abs(),
            Self::Depth { near, far } => curves::clamp01((far - v) / (far - near)),
        }
    }
}

const REMAPS: &str = "none, signed, abs, depth:NEAR:FAR";

impl FromStr for Remap {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = || Error::UnknownName { kind: "remap", given: s.to_string(), valid: REMAPS };
        match s {
            "none" => Ok(Self::None),
            "signed" => Ok(Self::Signed),
            "abs" => Ok(Self::Abs),
            _ => {
                let range = s.strip_prefix("depth:").ok_or_else(bad)?;
                let (near, far) = range.split_once(':').ok_or_else(bad)?;
                let near: f32 = near.parse().map_err(|_| bad())?;
                let far: f32 = far.parse().map_err(|_| bad())?;
                if near.is_finite() && far.is_finite() && near != far {
                    Ok(Self::Depth { near, far })
                } else {
                    Err(bad())
                }
            }
        }
    }
}

/// Everything `convert` needs besides the two paths.
#[derive(Debug, Clone, Default)]
pub struct ConvertOptions {
    /// For PNG and TGA output.
    pub tonemap: Tonemap,
    /// For PNG and TGA output, applied before the tonemap.
    pub remap: Remap,
    /// For OpenEXR output.
    pub exr: ExrOptions,
}

/// An 8-bit picture: 3 (RGB) or 4 (RGBA) bytes per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Ldr {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// 3 or 4.
    pub channels: usize,
    /// Interleaved bytes, rows top first.
    pub bytes: Vec<u8>,
}

/// Three colour planes and an optional alpha plane.
type Planes<'a> = (Vec<&'a [f32]>, Option<&'a [f32]>);

/// The planes shown as colour: `R,G,B` (with `A` if present); otherwise a
/// single channel as grey; otherwise exactly three channels (e.g. the `X,Y,Z`
/// of a normals layer) in order.
fn colour_planes(image: &Image) -> Result<Planes<'_>, Error> {
    if let (Some(r), Some(g), Some(b)) = (image.channel("R"), image.channel("G"), image.channel("B")) {
        return Ok((vec![r, g, b], image.channel("A")));
    }
    match image.channels.as_slice() {
        [one] => Ok((vec![&one.data; 3].into_iter().map(Vec::as_slice).collect(), None)),
        [a, b, c] => Ok((vec![&a.data[..], &b.data[..], &c.data[..]], None)),
        _ => Err(Error::NoSuchChannel {
            channel: "R, G, B (or a single channel)".to_string(),
            available: image.channel_names(),
        }),
    }
}

/// Tonemaps an image (or a selected layer) to 8 bits. Alpha, when present,
/// is clamped and quantised without exposure or curves.
pub fn to_ldr(image: &Image, tonemap: &Tonemap, remap: Remap) -> Result<Ldr, Error> {
    let (rgb, alpha) = colour_planes(image)?;
    let n = image.width * image.height;
    let channels = if alpha.is_some() { 4 } else { 3 };
    let mut colour = Vec::with_capacity(n * 3);
    tonemap.map_pixels((0..n).map(|i| [rgb[0][i], rgb[1][i], rgb[2][i]].map(|v| remap.apply(v))), &mut colour);
    let bytes = match alpha {
        Some(a) => colour
            .chunks_exact(3)
            .zip(a)
            .flat_map(|(c, &a)| [c[0], c[1], c[2], tonemap.quantise.quantise(curves::clamp01(a))])
            .collect(),
        None => colour,
    };
    Ok(Ldr { width: image.width, height: image.height, channels, bytes })
}

/// Writes `image` to `path` in the format its extension names. TGA holds
/// no alpha (the course format is 24-bit), so alpha is dropped there.
pub fn write_any(path: &Path, image: &Image, options: &ConvertOptions) -> Result<(), Error> {
    match Format::from_path(path)? {
        Format::Exr => write_exr(path, image, &options.exr),
        format => {
            let ldr = to_ldr(image, &options.tonemap, options.remap)?;
            let (w, h) = (ldr.width, ldr.height);
            let srgb = options.tonemap.transfer == Transfer::Srgb;
            match (format, ldr.channels) {
                (Format::Png, channels) => write_png_as(path, w, h, &ldr.bytes, PngSpec { alpha: channels == 4, srgb }),
                (_, 4) => write_tga(path, w, h, &drop_alpha(&ldr.bytes)),
                _ => write_tga(path, w, h, &ldr.bytes),
            }
        }
    }
}

fn drop_alpha(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::SampleType;

    fn image(channels: &[(&str, &[f32])]) -> Image {
        let mut image = Image::new(channels[0].1.len(), 1);
        for (name, data) in channels {
            image.push_channel(*name, SampleType::F32, data.to_vec()).unwrap();
        }
        image
    }

    #[test]
    fn course_tonemap_gives_the_cast_bytes() {
        let img = image(&[("R", &[0.5, 2.0]), ("G", &[f32::NAN, 0.1]), ("B", &[-1.0, 0.999])]);
        let ldr = to_ldr(&img, &Tonemap::course(), Remap::None).unwrap();
        assert_eq!(ldr.bytes, [127, 0, 0, 255, 25, 254]);
    }

    #[test]
    fn grey_and_three_channel_layers() {
        let grey = to_ldr(&image(&[("Y", &[0.5])]), &Tonemap::course(), Remap::None).unwrap();
        assert_eq!(grey.bytes, [127, 127, 127]);
        let normals = image(&[("X", &[-1.0]), ("Y", &[0.0]), ("Z", &[1.0])]);
        let signed = to_ldr(&normals, &Tonemap::course(), Remap::Signed).unwrap();
        assert_eq!(signed.bytes, [0, 127, 255]);
        let abs = to_ldr(&normals, &Tonemap::course(), Remap::Abs).unwrap();
        assert_eq!(abs.bytes, [255, 0, 255]);
        let two = image(&[("U", &[0.0]), ("V", &[0.0])]);
        assert!(to_ldr(&two, &Tonemap::course(), Remap::None).is_err());
    }

    #[test]
    fn depth_maps_near_to_white() {
        let remap: Remap = "depth:1:3".parse().unwrap();
        assert_eq!(remap.apply(1.0), 1.0);
        assert_eq!(remap.apply(2.0), 0.5);
        assert_eq!(remap.apply(10.0), 0.0);
        assert!("depth:1".parse::<Remap>().is_err());
        assert!("depth:2:2".parse::<Remap>().unwrap_err().to_string().contains("signed"));
    }

    #[test]
    fn alpha_is_kept_for_png() {
        let img = image(&[("R", &[1.0, 0.25]), ("G", &[0.0, 0.5]), ("B", &[0.0, 1.0]), ("A", &[0.5, 2.0])]);
        let ldr = to_ldr(&img, &Tonemap::course(), Remap::None).unwrap();
        assert_eq!((ldr.channels, ldr.bytes.as_slice()), (4, &[255, 0, 0, 127, 63, 127, 255, 255][..]));
        assert_eq!(drop_alpha(&ldr.bytes), [255, 0, 0, 63, 127, 255]);
    }
}
