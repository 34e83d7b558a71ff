//! The settings whose values are names from a closed set or small tables: passes,
//! the EXR table, previews, the depth range, the filter, the tonemap, adaptive
//! sampling and its target.
//!
//! ```toml
//! passes = ["beauty", "N", "Z"]         # or "all"
//! exr = { path = "{name}.exr", float = true, compression = "zip", zip_level = 2, multipart = false }
//! passes_ldr = ["N", { pass = "Z", path = "{name}.depth.tga" }]
//! depth = { near = 10, far = 25 }
//! filter = { kind = "gaussian", sigma = 0.5 }
//! tonemap = { preset = "filmic", exposure = 0.5 }
//! adaptive = { min = 4, max = 256, threshold = 0.01 }
//! target = { rmse = 0.005 }
//! metadata = { timestamp = true }
//! ```

use super::metadata::Metadata;
use super::quantities;
use super::value::{Choice, Cx, FromToml, Node, array, choice, finite, from_toml_by_choice, integer, table};
use crate::aov::Aov;
use crate::error::{Error, Origin, Problem, nearest};
use crate::filter::{Filter, FilterKind};
use crate::output::{ExrCompression, ZipLevel};
use crate::sampler::SamplerKind;
use crate::settings::{Adaptive, SpecularModel, Target, WeightNorm};
use imgtool::tonemap::{Operator, Quantise, Tonemap, Transfer};
use toml::de::DeValue;

impl Choice for WeightNorm {
    const CHOICES: &'static [(&'static str, Self)] = &[("course", WeightNorm::Course), ("max", WeightNorm::Max)];
}

impl Choice for SpecularModel {
    const CHOICES: &'static [(&'static str, Self)] =
        &[("phong", SpecularModel::Phong), ("blinn", SpecularModel::Blinn)];
}

impl Choice for SamplerKind {
    const CHOICES: &'static [(&'static str, Self)] =
        &[("uniform", SamplerKind::Uniform), ("random", SamplerKind::Random), ("jittered", SamplerKind::Jittered)];
}

impl Choice for FilterKind {
    const CHOICES: &'static [(&'static str, Self)] =
        &[("box", FilterKind::Box), ("tent", FilterKind::Tent), ("gaussian", FilterKind::Gaussian)];
}

impl Choice for ExrCompression {
    const CHOICES: &'static [(&'static str, Self)] = &[
        ("zip", ExrCompression::Zip),
        ("zips", ExrCompression::Zips),
        ("piz", ExrCompression::Piz),
        ("rle", ExrCompression::Rle),
        ("none", ExrCompression::None),
    ];
}

/// How the `N` preview shows normals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NormalsStyle {
    /// `(n + 1) / 2`.
    #[default]
    Signed,
    /// `|n|` per channel (the course's `-normals`).
    Abs,
}

impl Choice for NormalsStyle {
    const CHOICES: &'static [(&'static str, Self)] = &[("signed", NormalsStyle::Signed), ("abs", NormalsStyle::Abs)];
}

/// Named tonemapping presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TonemapPreset {
    /// The course's bytes: clamp, no transfer curve, truncate.
    Course,
    /// ACES filmic with the sRGB curve, rounded: a display-ready look.
    Filmic,
}

impl Choice for TonemapPreset {
    const CHOICES: &'static [(&'static str, Self)] =
        &[("course", TonemapPreset::Course), ("filmic", TonemapPreset::Filmic)];
}

from_toml_by_choice!(WeightNorm, SpecularModel, SamplerKind, NormalsStyle);

/// The pass named by a string node, with "did you mean" for a misspelt one.
pub fn pass(node: &Node<'_>, cx: &Cx<'_>) -> Result<Aov, Error> {
    let Some(name) = node.get_ref().as_str() else { return Err(cx.expected(node, "a pass name")) };
    Aov::ALL.iter().copied().find(|a| a.name() == name).ok_or_else(|| {
        let names = Aov::ALL.iter().map(|a| a.name());
        let problem = Problem::NotAChoice {
            key: cx.key.clone(),
            found: format!("'{}'", crate::source::quote(name).trim_matches('\'')),
            choices: names.clone().map(str::to_string).collect(),
            suggestion: nearest(name, names),
        };
        cx.error(node, problem)
    })
}

/// `passes = "all"` or a list of pass names.
#[derive(Debug, Clone, PartialEq)]
pub enum PassList {
    /// Every pass.
    All,
    /// The named passes.
    Named(Vec<Aov>),
}

impl FromToml for PassList {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        match node.get_ref() {
            DeValue::String(s) if s == "all" => Ok(PassList::All),
            DeValue::String(_) => Err(cx.expected(node, "\"all\" or a list of pass names")),
            DeValue::Array(items) => {
                items.iter().map(|item| pass(item, cx)).collect::<Result<_, _>>().map(PassList::Named)
            }
            _ => Err(cx.expected(node, "\"all\" or a list of pass names")),
        }
    }
    const BARE_WORD: bool = true;
}

/// `exr = "path"` or a table; every key optional so that layers merge key by key.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawExr {
    /// Where to write it (`{name}` expands).
    pub path: Option<String>,
    /// Every channel as f32.
    pub float: Option<bool>,
    /// One part per pass (opt-in).
    pub multipart: Option<bool>,
    /// Lossless compression.
    pub compression: Option<ExrCompression>,
    /// zlib's level for ZIP and ZIPS.
    pub zip_level: Option<ZipLevel>,
}

impl RawExr {
    /// `self`'s keys, and `base`'s where `self` has none.
    pub fn over(&self, base: &RawExr) -> RawExr {
        RawExr {
            path: self.path.clone().or_else(|| base.path.clone()),
            float: self.float.or(base.float),
            multipart: self.multipart.or(base.multipart),
            compression: self.compression.or(base.compression),
            zip_level: self.zip_level.or(base.zip_level),
        }
    }
}

impl FromToml for RawExr {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        if let Some(path) = node.get_ref().as_str() {
            return Ok(RawExr { path: Some(path.to_string()), ..RawExr::default() });
        }
        let mut exr = RawExr::default();
        table(node, cx, &["path", "float", "multipart", "compression", "zip_level"], |key, value, cx| {
            match key {
                "path" => exr.path = Some(String::from_toml(value, cx)?),
                "float" => exr.float = Some(bool::from_toml(value, cx)?),
                "multipart" => exr.multipart = Some(bool::from_toml(value, cx)?),
                "zip_level" => exr.zip_level = Some(zip_level(value, cx)?),
                _ => exr.compression = Some(choice(value, cx)?),
            }
            Ok(())
        })?;
        Ok(exr)
    }
    const BARE_WORD: bool = true;
}

/// `exr.zip_level`: a whole number in [`ZipLevel::RANGE`].
fn zip_level(node: &Node<'_>, cx: &Cx<'_>) -> Result<ZipLevel, Error> {
    let level = integer(node, cx)?;
    u8::try_from(level).ok().and_then(ZipLevel::new).ok_or_else(|| {
        let (low, high) = (ZipLevel::RANGE.start(), ZipLevel::RANGE.end());
        let rule = format!("is not a zlib level ({low} fastest to {high} smallest)");
        cx.error(node, Problem::OutOfRange { key: cx.key.clone(), value: level.to_string(), rule })
    })
}

/// One entry of `passes_ldr`: a pass, and optionally the file it goes to.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewSpec {
    /// The pass.
    pub pass: Aov,
    /// Where to write it (`{name}` expands); default `{name}.PASS.png` beside the
    /// first output.
    pub path: Option<String>,
    /// Where this entry was written (each preview is its own output).
    pub origin: Origin,
}

impl FromToml for Vec<PreviewSpec> {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        let spec = |item: &Node<'_>| {
            if item.get_ref().as_str().is_some() {
                return Ok(PreviewSpec { pass: pass(item, cx)?, path: None, origin: cx.origin(item.span()) });
            }
            let (mut aov, mut path) = (None, None);
            table(item, cx, &["pass", "path"], |key, value, cx| {
                match key {
                    "pass" => aov = Some(pass(value, cx)?),
                    _ => path = Some(String::from_toml(value, cx)?),
                }
                Ok(())
            })?;
            let pass = aov.ok_or_else(|| cx.error(item, Problem::Missing(format!("{}.pass", cx.key))))?;
            Ok(PreviewSpec { pass, path, origin: cx.origin(item.span()) })
        };
        array(node, cx)?.iter().map(spec).collect()
    }
}

/// The range of the `Z` preview: white at `near`, black at `far`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthRange {
    /// Distance drawn white.
    pub near: f32,
    /// Distance drawn black.
    pub far: f32,
}

impl DepthRange {
    /// A checked range.
    pub fn new(near: f64, far: f64) -> Result<DepthRange, Problem> {
        let fits = |v: f64| v.is_finite() && v.abs() <= f64::from(f32::MAX);
        if !(fits(near) && fits(far) && far > near) {
            return Err(Problem::OutOfRange {
                key: "depth".into(),
                value: format!("{{ near = {near}, far = {far} }}"),
                rule: "needs finite near < far".into(),
            });
        }
        Ok(DepthRange { near: near as f32, far: far as f32 })
    }
}

impl FromToml for DepthRange {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        let (mut near, mut far) = (None, None);
        table(node, cx, &["near", "far"], |key, value, cx| {
            let v = finite(value, cx)?;
            if key == "near" {
                near = Some(v)
            } else {
                far = Some(v)
            }
            Ok(())
        })?;
        let missing = |key: &str| cx.error(node, Problem::Missing(format!("depth.{key}")));
        DepthRange::new(near.ok_or_else(|| missing("near"))?, far.ok_or_else(|| missing("far"))?)
            .map_err(|p| cx.error(node, p))
    }
}

impl FromToml for Filter {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        let (mut kind, mut size) = (None, None);
        table(node, cx, &["kind", "radius", "sigma"], |key, value, cx| {
            match key {
                "kind" => kind = Some(choice::<FilterKind>(value, cx)?),
                _ => size = Some((key.to_string(), finite(value, cx)?, value.span())),
            }
            Ok(())
        })?;
        let kind = kind.ok_or_else(|| cx.error(node, Problem::Missing("filter.kind".into())))?;
        let wanted = if kind == FilterKind::Gaussian { "sigma" } else { "radius" };
        let Some((key, size, _)) = size else {
            return Err(
                cx.error(node, Problem::Missing(format!("filter.{wanted} (a {} filter's size)", kind.choice_name())))
            );
        };
        if key != wanted {
            let message = format!("filter.{key} does not apply to a {} filter; it takes {wanted}", kind.choice_name());
            return Err(cx.error(node, Problem::Malformed(message)));
        }
        Filter::new(kind, size).map_err(|rule| {
            cx.error(node, Problem::OutOfRange { key: format!("filter.{key}"), value: size.to_string(), rule })
        })
    }
}

impl FromToml for Tonemap {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        let keys = ["preset", "exposure", "operator", "transfer", "quantise"];
        let (mut preset, mut exposure) = (None, None);
        let (mut operator, mut transfer, mut quantise) = (None, None, None);
        table(node, cx, &keys, |key, value, cx| {
            let text = || String::from_toml(value, cx);
            let bad = |e: imgtool::Error| cx.error(value, Problem::Malformed(format!("{}: {e}", cx.key)));
            match key {
                "preset" => preset = Some(choice::<TonemapPreset>(value, cx)?),
                "exposure" => exposure = Some(finite(value, cx)? as f32),
                "operator" => operator = Some(text()?.parse::<Operator>().map_err(bad)?),
                "transfer" => transfer = Some(text()?.parse::<Transfer>().map_err(bad)?),
                _ => quantise = Some(text()?.parse::<Quantise>().map_err(bad)?),
            }
            Ok(())
        })?;
        let base = match preset {
            Some(TonemapPreset::Filmic) => {
                Tonemap { exposure: 0.0, operator: Operator::Aces, transfer: Transfer::Srgb, quantise: Quantise::Round }
            }
            Some(TonemapPreset::Course) | None => Tonemap::course(),
        };
        Ok(Tonemap {
            exposure: exposure.unwrap_or(base.exposure),
            operator: operator.unwrap_or(base.operator),
            transfer: transfer.unwrap_or(base.transfer),
            quantise: quantise.unwrap_or(base.quantise),
        })
    }
}

/// `adaptive = { min = 4, max = 256, threshold = 0.01 }` (`flat_stop = false` turns the
/// flat-pixel rule off), or `adaptive = false`: fixed-count sampling (what `--set` and
/// `tradeoff --vary` use to compare with it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AdaptiveSpec {
    /// Fixed-count sampling.
    Off,
    /// Adaptive sampling (its target comes from the `target` key).
    On(Adaptive),
}

impl FromToml for AdaptiveSpec {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        if node.get_ref().as_bool() == Some(false) {
            return Ok(AdaptiveSpec::Off);
        }
        let (mut min, mut max, mut threshold, mut flat_stop) = (None, None, None, true);
        table(node, cx, &["min", "max", "threshold", "flat_stop"], |key, value, cx| {
            match key {
                "min" => min = Some(integer(value, cx)?),
                "max" => max = Some(integer(value, cx)?),
                "threshold" => threshold = Some(finite(value, cx)?),
                _ => flat_stop = bool::from_toml(value, cx)?,
            }
            Ok(())
        })
        .map_err(|e| if node.get_ref().as_table().is_none() { cx.expected(node, "a table or false") } else { e })?;
        let missing = |key: &str| cx.error(node, Problem::Missing(format!("adaptive.{key}")));
        let (min, max) = (min.ok_or_else(|| missing("min"))?, max.ok_or_else(|| missing("max"))?);
        quantities::adaptive(min, max, threshold, flat_stop).map(AdaptiveSpec::On).map_err(|p| cx.error(node, p))
    }
}

impl FromToml for Target {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        let (mut rmse, mut seconds) = (None, None);
        table(node, cx, &["rmse", "seconds"], |key, value, cx| {
            let v = Some(finite(value, cx)?);
            if key == "rmse" {
                rmse = v
            } else {
                seconds = v
            }
            Ok(())
        })?;
        quantities::target(rmse, seconds).map_err(|p| cx.error(node, p))
    }
}

impl FromToml for Metadata {
    fn from_toml(node: &Node<'_>, cx: &Cx<'_>) -> Result<Self, Error> {
        let mut metadata = Metadata::default();
        table(node, cx, &["timestamp"], |_, value, cx| {
            metadata.timestamp = bool::from_toml(value, cx)?;
            Ok(())
        })?;
        Ok(metadata)
    }
}
