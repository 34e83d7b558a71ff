//! Linear `f32` to 8 bits, as `shared/docs/pipeline.md` defines it:
//! exposure (× 2^EV) → operator → transfer curve → quantise.
//!
//! `Tonemap::course()` (clamp, no transfer, truncate) reproduces the course's
//! TGAs byte for byte: `(c * 255.0) as u8`, NaN → 0. Each stage is a pure
//! function in [`curves`]; the renderer may reuse this module.
//!
//! Names on the command line: operators `clamp`, `reinhard`,
//! `reinhard-extended:W`, `aces`, `agx`, `pbr-neutral`; transfers `none`,
//! `srgb`, `gamma:G`; quantisers `truncate`, `round`.

pub mod curves;

use std::fmt;
use std::str::FromStr;

use crate::error::Error;

/// The tone curve from scene-linear to display-linear values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Operator {
    /// Clamp to [0, 1] (the course).
    Clamp,
    /// `x / (1 + x)`.
    Reinhard,
    /// Reinhard with a white point that maps to 1.
    ReinhardExtended {
        /// Scene value shown as white.
        white: f32,
    },
    /// Narkowicz's ACES filmic fit.
    Aces,
    /// AgX base with the polynomial sigmoid.
    Agx,
    /// Khronos PBR Neutral.
    PbrNeutral,
}

/// The encoding from display-linear values to code values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transfer {
    /// Linear code values (the course).
    None,
    /// The piecewise sRGB curve.
    Srgb,
    /// A pure power `x^(1/g)`.
    Gamma(f32),
}

/// How a code value in [0, 1] becomes a byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantise {
    /// `(x * 255) as u8`, toward zero (the course).
    Truncate,
    /// Nearest byte.
    Round,
}

/// The whole pipeline from linear `f32` to bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tonemap {
    /// Exposure in stops: values are multiplied by `2^exposure` first.
    pub exposure: f32,
    /// Tone curve.
    pub operator: Operator,
    /// Encoding curve.
    pub transfer: Transfer,
    /// Byte conversion.
    pub quantise: Quantise,
}

impl Default for Tonemap {
    fn default() -> Self {
        Self::course()
    }
}

impl Tonemap {
    /// The course's conversion: clamp, no transfer, truncate.
    pub const fn course() -> Self {
        Self { exposure: 0.0, operator: Operator::Clamp, transfer: Transfer::None, quantise: Quantise::Truncate }
    }

    /// Exposure, operator and transfer: the code values in [0, 1] before
    /// quantising (NaN passes through and quantises to 0).
    pub fn encode(&self, rgb: [f32; 3]) -> [f32; 3] {
        self.encode_scaled(rgb, self.exposure_scale())
    }

    /// `2^exposure`, the factor [`Tonemap::encode`] multiplies by: an image takes it
    /// once ([`Tonemap::map_pixels`]; `exp2f` per pixel was a tenth of writing a small
    /// TGA). Exactly 1 for no exposure, as `exp2f(0)` is.
    fn exposure_scale(&self) -> f32 {
        if self.exposure == 0.0 { 1.0 } else { libm::exp2f(self.exposure) }
    }

    /// [`Tonemap::encode`] with the exposure's factor given.
    fn encode_scaled(&self, rgb: [f32; 3], scale: f32) -> [f32; 3] {
        let exposed = rgb.map(|c| c * scale);
        self.operator.apply(exposed).map(|c| self.transfer.encode(curves::clamp01(c)))
    }

    /// One linear RGB pixel to bytes.
    pub fn map(&self, rgb: [f32; 3]) -> [u8; 3] {
        self.encode(rgb).map(|c| self.quantise.quantise(c))
    }

    /// A grey value (a single-channel pass) to a byte, as `map([v; 3])`.
    pub fn map_grey(&self, v: f32) -> u8 {
        self.map([v; 3])[0]
    }

    /// [`Tonemap::map`] of every pixel, three bytes each appended to `out`: the bytes
    /// of mapping them one by one, for an image at a time. The exposure's factor is
    /// taken and the quantiser chosen once, not per pixel: chosen per pixel, the
    /// compiler computes both quantisers and picks one, and rounding is a library call
    /// without SSE4.1 (a tenth of writing a small TGA).
    ///
    /// The course's curve (clamp, no transfer: every course TGA and the default) has a
    /// loop of its own, the same operations per channel with nothing chosen per pixel:
    /// through the general stages it was a call per pixel that matched the operator and
    /// the transfer of each channel (3 % of the seed batch's instructions).
    pub fn map_pixels(&self, pixels: impl Iterator<Item = [f32; 3]>, out: &mut Vec<u8>) {
        let scale = self.exposure_scale();
        out.reserve(pixels.size_hint().0.saturating_mul(3));
        if self.operator == Operator::Clamp && self.transfer == Transfer::None {
            // `encode_scaled` with these stages: clamp01 as the operator, then as the
            // transfer's input.
            let clamped = |c: f32| curves::clamp01(curves::clamp01(c * scale));
            match self.quantise {
                Quantise::Truncate => pixels.for_each(|p| out.extend(p.map(|c| curves::quantise_truncate(clamped(c))))),
                Quantise::Round => pixels.for_each(|p| out.extend(p.map(|c| curves::quantise_round(clamped(c))))),
            }
            return;
        }
        match self.quantise {
            Quantise::Truncate => {
                pixels.for_each(|p| out.extend(self.encode_scaled(p, scale).map(curves::quantise_truncate)))
            }
            Quantise::Round => {
                pixels.for_each(|p| out.extend(self.encode_scaled(p, scale).map(curves::quantise_round)))
            }
        }
    }

    /// [`Tonemap::map_grey`] of every value, as three equal bytes appended to `out`
    /// ([`Tonemap::map_pixels`] of `[v; 3]`, whose first byte is `map_grey`'s).
    pub fn map_grey_pixels(&self, values: impl Iterator<Item = f32>, out: &mut Vec<u8>) {
        let start = out.len();
        self.map_pixels(values.map(|v| [v; 3]), out);
        for pixel in out[start..].chunks_exact_mut(3) {
            pixel[1] = pixel[0];
            pixel[2] = pixel[0];
        }
    }
}

impl Operator {
    /// Scene-linear RGB to display-linear RGB.
    pub fn apply(&self, rgb: [f32; 3]) -> [f32; 3] {
        match *self {
            Self::Clamp => rgb.map(curves::clamp01),
            Self::Reinhard => rgb.map(curves::reinhard),
            Self::ReinhardExtended { white } => rgb.map(|c| curves::reinhard_extended(c, white)),
            Self::Aces => rgb.map(curves::aces_narkowicz),
            Self::Agx => curves::agx(rgb),
            Self::PbrNeutral => curves::pbr_neutral(rgb),
        }
    }
}

impl Transfer {
    /// Display-linear value in [0, 1] to a code value in [0, 1].
    pub fn encode(&self, x: f32) -> f32 {
        match *self {
            Self::None => x,
            Self::Srgb => curves::srgb_encode(x),
            Self::Gamma(g) => curves::gamma_encode(x, g),
        }
    }
}

impl Quantise {
    /// Code value to byte (saturating; NaN → 0).
    pub fn quantise(&self, x: f32) -> u8 {
        match self {
            Self::Truncate => curves::quantise_truncate(x),
            Self::Round => curves::quantise_round(x),
        }
    }
}

const OPERATORS: &str = "clamp, reinhard, reinhard-extended:WHITE, aces, agx, pbr-neutral";
const TRANSFERS: &str = "none, srgb, gamma:G";
const QUANTISERS: &str = "truncate, round";

/// Splits `name:value` and parses the value as a positive finite number.
fn parameter(s: &str, prefix: &str, kind: &'static str, valid: &'static str) -> Option<Result<f32, Error>> {
    let value = s.strip_prefix(prefix)?;
    let parsed = value.parse::<f32>().ok().filter(|v| v.is_finite() && *v > 0.0);
    Some(parsed.ok_or_else(|| Error::UnknownName { kind, given: s.to_string(), valid }))
}

impl FromStr for Operator {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        let kind = "tonemap operator";
        Ok(match s {
            "clamp" => Self::Clamp,
            "reinhard" => Self::Reinhard,
            "aces" => Self::Aces,
            "agx" => Self::Agx,
            "pbr-neutral" => Self::PbrNeutral,
            _ => match parameter(s, "reinhard-extended:", kind, OPERATORS) {
                Some(white) => Self::ReinhardExtended { white: white? },
                None => {
                    return Err(Error::UnknownName { kind, given: s.to_string(), valid: OPERATORS });
                }
            },
        })
    }
}

impl FromStr for Transfer {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        let kind = "transfer curve";
        Ok(match s {
            "none" => Self::None,
            "srgb" => Self::Srgb,
            _ => match parameter(s, "gamma:", kind, TRANSFERS) {
                Some(g) => Self::Gamma(g?),
                None => {
                    return Err(Error::UnknownName { kind, given: s.to_string(), valid: TRANSFERS });
                }
            },
        })
    }
}

impl FromStr for Quantise {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "truncate" => Ok(Self::Truncate),
            "round" => Ok(Self::Round),
            _ => Err(Error::UnknownName { kind: "quantiser", given: s.to_string(), valid: QUANTISERS }),
        }
    }
}

impl fmt::Display for Operator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Clamp => f.write_str("clamp"),
            Self::Reinhard => f.write_str("reinhard"),
            Self::ReinhardExtended { white } => write!(f, "reinhard-extended:{white}"),
            Self::Aces => f.write_str("aces"),
            Self::Agx => f.write_str("agx"),
            Self::PbrNeutral => f.write_str("pbr-neutral"),
        }
    }
}

impl fmt::Display for Transfer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::None => f.write_str("none"),
            Self::Srgb => f.write_str("srgb"),
            Self::Gamma(g) => write!(f, "gamma:{g}"),
        }
    }
}

impl fmt::Display for Quantise {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Truncate => "truncate",
            Self::Round => "round",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A whole image mapped at once gives the bytes of mapping its pixels one by one,
    /// for every operator, transfer and quantiser, with and without exposure, over
    /// values inside and outside [0, 1], NaN and infinities included.
    #[test]
    fn whole_images_map_as_their_pixels_do() {
        let values = [0.0, -0.0, 0.25, 0.5, 0.999, 1.0, 1.5, 17.0, -0.3, f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
        let pixels: Vec<[f32; 3]> = values
            .iter()
            .flat_map(|&a| values.iter().map(move |&b| [a, b, values[(a.to_bits() as usize + 3) % values.len()]]))
            .collect();
        let operators = [
            Operator::Clamp,
            Operator::Reinhard,
            Operator::ReinhardExtended { white: 4.0 },
            Operator::Aces,
            Operator::Agx,
            Operator::PbrNeutral,
        ];
        for operator in operators {
            for transfer in [Transfer::None, Transfer::Srgb, Transfer::Gamma(2.2)] {
                for quantise in [Quantise::Truncate, Quantise::Round] {
                    for exposure in [0.0, 1.5] {
                        let tm = Tonemap { exposure, operator, transfer, quantise };
                        let mut whole = Vec::new();
                        tm.map_pixels(pixels.iter().copied(), &mut whole);
                        let one_by_one: Vec<u8> = pixels.iter().flat_map(|&p| tm.map(p)).collect();
                        assert_eq!(whole, one_by_one, "{tm:?}");
                        let mut grey = Vec::new();
                        tm.map_grey_pixels(values.iter().copied(), &mut grey);
                        let grey_one_by_one: Vec<u8> = values.iter().flat_map(|&v| [tm.map_grey(v); 3]).collect();
                        assert_eq!(grey, grey_one_by_one, "{tm:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn no_exposure_scales_by_exactly_what_exp2f_gives() {
        // The fast path for no exposure must be the bits `exp2f(0)` gave before it.
        assert_eq!(libm::exp2f(std::hint::black_box(0.0)).to_bits(), 1.0f32.to_bits());
        assert_eq!(libm::exp2f(std::hint::black_box(-0.0)).to_bits(), 1.0f32.to_bits());
        for exposure in [0.0, -0.0, 0.5, -2.0, 3.25] {
            let tm = Tonemap { exposure, operator: Operator::Reinhard, ..Tonemap::course() };
            assert_eq!(tm.exposure_scale().to_bits(), libm::exp2f(exposure).to_bits(), "{exposure}");
        }
    }

    #[test]
    fn course_is_byte_exact_with_the_cast() {
        let course = Tonemap::course();
        let specials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 1.0, 1.0001, -3.0];
        let ramp = (0..=100_000).map(|i| i as f32 / 80_000.0 - 0.1);
        for c in specials.into_iter().chain(ramp) {
            assert_eq!(course.map([c, 0.5, c]), [(c * 255.0) as u8, 127, (c * 255.0) as u8], "{c}");
        }
        assert_eq!(course.map_grey(f32::NAN), 0);
    }

    #[test]
    fn exposure_doubles_per_stop() {
        let t = Tonemap { exposure: 1.0, ..Tonemap::course() };
        assert_eq!(t.map([0.25, 0.5, 0.0]), [127, 255, 0]);
    }

    #[test]
    fn names_parse_and_print_back() {
        for name in ["clamp", "reinhard", "reinhard-extended:4", "aces", "agx", "pbr-neutral"] {
            assert_eq!(name.parse::<Operator>().unwrap().to_string(), name);
        }
        for name in ["none", "srgb", "gamma:2.2"] {
            assert_eq!(name.parse::<Transfer>().unwrap().to_string(), name);
        }
        for name in ["truncate", "round"] {
            assert_eq!(name.parse::<Quantise>().unwrap().to_string(), name);
        }
    }

    #[test]
    fn bad_names_list_the_valid_ones() {
        let err = "filmic".parse::<Operator>().unwrap_err().to_string();
        assert!(err.contains("filmic") && err.contains("pbr-neutral"), "{err}");
        let err = "gamma:-1".parse::<Transfer>().unwrap_err().to_string();
        assert!(err.contains("srgb"), "{err}");
        assert!("reinhard-extended:x".parse::<Operator>().is_err());
        let err = "floor".parse::<Quantise>().unwrap_err().to_string();
        assert!(err.contains("truncate, round"), "{err}");
    }

    #[test]
    fn srgb_and_round_pipeline() {
        let t = Tonemap { transfer: Transfer::Srgb, quantise: Quantise::Round, ..Tonemap::course() };
        // sRGB(0.18) = 0.46136 → 117.6 → 118
        assert_eq!(t.map_grey(0.18), 118);
    }
}
