//! TOML job files: raw serde structs (`deny_unknown_fields`) merged as
//! `[defaults]` < `[[job]]` < `--set`, then resolved into checked [`Job`]s.
//!
//! ```toml
//! [defaults]
//! size = [200, 200]
//! shadows = true
//! weight = 0.01
//! passes = "all"
//! exr = "../out/{name}.exr"
//! ldr = ["../out/{name}.tga"]
//! tonemap = { preset = "course" }
//!
//! [[job]]
//! name = "output4_04{suffix}"
//! scene = "../scenes/course/scene4_04_reflective_sphere.txt"
//! bounces = [0, 1, 2, 3]          # a sweep: one job per value
//! suffix = ["a", "b", "c", "d"]
//! ```

use super::{Job, Preview};
use crate::aov::{Aov, PassSet};
use crate::error::{Error, Result};
use crate::filter::RawFilter;
use crate::output::{ExrCompression, ExrSettings, LdrFormat, PreviewMapping};
use crate::sampler::{self, SamplerKind};
use crate::settings::{MAX_BOUNCES, RenderSettings, SpecularModel, WeightNorm};
use imgtool::tonemap::{Operator, Quantise, Tonemap, Transfer};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A value or a list of values (a sweep).
#[derive(Debug, Clone, PartialEq)]
pub enum OneOrMany<T> {
    /// One value.
    One(T),
    /// One job per value.
    Many(Vec<T>),
}

/// By hand rather than `#[serde(untagged)]`, whose error ("did not match any variant")
/// would hide the element's own message (e.g. "bounces -1 is outside 0..=64").
impl<'de, T: serde::de::DeserializeOwned> Deserialize<'de> for OneOrMany<T> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        match toml::Value::deserialize(deserializer)? {
            toml::Value::Array(items) => items
                .into_iter()
                .map(|item| T::deserialize(item).map_err(|e| D::Error::custom(e.message())))
                .collect::<std::result::Result<Vec<T>, _>>()
                .map(OneOrMany::Many),
            one => T::deserialize(one).map(OneOrMany::One).map_err(|e| D::Error::custom(e.message())),
        }
    }
}

impl<T: Clone> OneOrMany<T> {
    fn values(&self) -> Vec<T> {
        match self {
            OneOrMany::One(v) => vec![v.clone()],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// Reads a string key through `FromStr`, so a bad value is a TOML error at its key.
fn parsed<'de, D, T>(deserializer: D) -> std::result::Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: std::str::FromStr,
    T::Err: std::fmt::Display,
{
    let text = Option::<String>::deserialize(deserializer)?;
    text.map(|t| t.parse().map_err(serde::de::Error::custom)).transpose()
}

/// `size = [w, h]`: both positive.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(try_from = "[i64; 2]")]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl TryFrom<[i64; 2]> for Size {
    type Error = String;
    fn try_from([w, h]: [i64; 2]) -> std::result::Result<Self, String> {
        match (u32::try_from(w), u32::try_from(h)) {
            (Ok(width), Ok(height)) if width > 0 && height > 0 => Ok(Size { width, height }),
            _ => Err(format!("size [{w}, {h}] is not a positive image size")),
        }
    }
}

/// `bounces`: a recursion depth in `0..=MAX_BOUNCES`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(try_from = "i64")]
pub struct Bounces(pub u32);

impl TryFrom<i64> for Bounces {
    type Error = String;
    fn try_from(b: i64) -> std::result::Result<Self, String> {
        if (0..=MAX_BOUNCES as i64).contains(&b) {
            Ok(Bounces(b as u32))
        } else {
            Err(format!("bounces {b} is outside 0..={MAX_BOUNCES}"))
        }
    }
}

/// `weight`: a finite, non-negative cut-off.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(try_from = "f64")]
pub struct Weight(pub f32);

impl TryFrom<f64> for Weight {
    type Error = String;
    fn try_from(w: f64) -> std::result::Result<Self, String> {
        if w.is_finite() && w >= 0.0 {
            Ok(Weight(w as f32))
        } else {
            Err(format!("weight {w} must be a finite, non-negative number"))
        }
    }
}

/// `passes = "all"` or a list of pass names.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum PassList {
    /// `"all"`.
    Keyword(AllPasses),
    /// Named passes.
    List(Vec<Aov>),
}

/// The keyword `all`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum AllPasses {
    /// Every pass.
    All,
}

/// The `tonemap` table.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawTonemap {
    /// `"course"`: clamp, no transfer curve, truncate (byte-exact course TGAs).
    pub preset: Option<TonemapPreset>,
    /// Exposure in stops.
    pub exposure: Option<f32>,
    /// `clamp`, `reinhard`, `reinhard-extended:W`, `aces`, `agx`, `pbr-neutral`.
    #[serde(default, deserialize_with = "parsed")]
    pub operator: Option<Operator>,
    /// `none`, `srgb`, `gamma:G`.
    #[serde(default, deserialize_with = "parsed")]
    pub transfer: Option<Transfer>,
    /// `truncate` or `round`.
    #[serde(default, deserialize_with = "parsed")]
    pub quantise: Option<Quantise>,
}

/// Named tonemapping presets.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum TonemapPreset {
    /// The course's bytes.
    Course,
    /// ACES filmic with the sRGB curve, rounded: a display-ready look.
    Filmic,
}

/// `exr = "path"` or an `[job.exr]` table.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum RawExrSpec {
    /// Just the path.
    Path(String),
    /// Path and storage options.
    Table(RawExr),
}

impl RawExrSpec {
    fn table(&self) -> RawExr {
        match self {
            RawExrSpec::Path(path) => RawExr { path: Some(path.clone()), ..RawExr::default() },
            RawExrSpec::Table(table) => table.clone(),
        }
    }
}

/// The `[job.exr]` table.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawExr {
    /// Where to write it (`{name}` expands).
    pub path: Option<String>,
    /// Every channel as f32.
    pub float: Option<bool>,
    /// One part per pass (opt-in).
    pub multipart: Option<bool>,
    /// Lossless compression: `zip` (default), `zips`, `piz`, `rle` or `none`.
    pub compression: Option<ExrCompression>,
}

/// The `depth` preview range.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawDepth {
    /// Distance drawn white.
    pub near: Option<f32>,
    /// Distance drawn black.
    pub far: Option<f32>,
}

/// How normals previews are drawn.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum NormalsPreview {
    /// `(n + 1) / 2`.
    Signed,
    /// `|n|` (the course).
    Abs,
}

/// Every key a `[defaults]` table or `[[job]]` entry may hold.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawJob {
    /// Job name; `{suffix}` and `{bounces}`/`{weight}` expand in sweeps.
    pub name: Option<String>,
    /// The course scene, relative to the job file.
    pub scene: Option<String>,
    /// `[width, height]`.
    pub size: Option<Size>,
    /// Cast shadow rays.
    pub shadows: Option<bool>,
    /// Recursion depth (a list sweeps).
    pub bounces: Option<OneOrMany<Bounces>>,
    /// Weight cut-off (a list sweeps).
    pub weight: Option<OneOrMany<Weight>>,
    /// How the weight is measured.
    pub weight_norm: Option<WeightNorm>,
    /// Flip normals to face the ray.
    pub shade_back: Option<bool>,
    /// `phong` or `blinn`.
    pub specular: Option<SpecularModel>,
    /// Camera samples per pixel (default 1; a list sweeps).
    pub samples: Option<OneOrMany<i64>>,
    /// `uniform` (default), `random` or `jittered`.
    pub sampler: Option<SamplerKind>,
    /// Reconstruction filter, `[job.filter]` (default: a box of radius ½).
    pub filter: Option<RawFilter>,
    /// Name suffixes of a sweep's jobs, in order.
    pub suffix: Option<Vec<String>>,
    /// Passes written into the EXR.
    pub passes: Option<PassList>,
    /// The EXR: a path, or a table with `path`, `float`, `multipart`, `compression`.
    pub exr: Option<RawExrSpec>,
    /// Tonemapped beauty images.
    pub ldr: Option<Vec<String>>,
    /// Passes to preview as `{name}.PASS.png` next to the first LDR or EXR.
    pub passes_ldr: Option<Vec<Aov>>,
    /// Tonemapping.
    pub tonemap: Option<RawTonemap>,
    /// Depth preview range.
    pub depth: Option<RawDepth>,
    /// Normals preview style.
    pub normals: Option<NormalsPreview>,
}

/// A whole job file.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawFile {
    /// The folder outputs are relative to (relative to the job file; created when
    /// rendering). Default: the job file's folder.
    pub out_dir: Option<String>,
    /// Settings every job starts from.
    #[serde(default)]
    pub defaults: RawJob,
    /// The jobs.
    #[serde(default)]
    pub job: Vec<RawJob>,
}

macro_rules! merge_fields {
    ($base:expr, $over:expr, $($field:ident),*) => {
        RawJob { exr: merge_exr(&$base.exr, &$over.exr), $($field: $over.$field.clone().or_else(|| $base.$field.clone()),)* }
    };
}

/// EXR settings merge key by key, so `[defaults.exr] float = true` survives a job's
/// `exr = "path"`.
fn merge_exr(base: &Option<RawExrSpec>, over: &Option<RawExrSpec>) -> Option<RawExrSpec> {
    match (base, over) {
        (Some(b), Some(o)) => {
            let (b, o) = (b.table(), o.table());
            Some(RawExrSpec::Table(RawExr {
                path: o.path.or(b.path),
                float: o.float.or(b.float),
                multipart: o.multipart.or(b.multipart),
                compression: o.compression.or(b.compression),
            }))
        }
        (b, o) => o.clone().or_else(|| b.clone()),
    }
}

impl RawJob {
    /// `self` with every key `over` sets replaced.
    pub fn merged(&self, over: &RawJob) -> RawJob {
        merge_fields!(
            self,
            over,
            name,
            scene,
            size,
            shadows,
            bounces,
            weight,
            weight_norm,
            shade_back,
            specular,
            samples,
            sampler,
            filter,
            suffix,
            passes,
            ldr,
            passes_ldr,
            tonemap,
            depth,
            normals
        )
    }
}

/// Where a job file's paths resolve and which overrides apply.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Outputs go under this folder instead of the job file's.
    pub out_dir: Option<PathBuf>,
    /// `key=value` overrides applied to every job.
    pub overrides: Vec<String>,
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    let place = e.span().map(|s| {
        let (line, col) = line_col(text, s.start);
        format!("{line}:{col}: ")
    });
    Error::Job { path: path.to_path_buf(), message: format!("{}{}", place.unwrap_or_default(), e.message().trim()) }
}

/// The jobs of a job file, and the output folder it names (or `--out-dir`), which a
/// render creates before writing.
#[derive(Debug, Clone)]
pub struct JobFile {
    /// The jobs, sweeps expanded, in file order.
    pub jobs: Vec<Job>,
    /// `out_dir` resolved against the job file, or `--out-dir`; `None` when neither is set.
    pub out_dir: Option<PathBuf>,
}

/// `a/b/../c` → `a/c`, lexically, so messages and headers name paths as a person would.
fn tidy(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    if out.as_os_str().is_empty() { PathBuf::from(".") } else { out }
}

/// Reads a job file into its jobs.
pub fn load(path: &Path, options: &LoadOptions) -> Result<JobFile> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    load_str(path, &text, options)
}

/// Parses job-file text as if read from `path` (touches no file; the fuzz target's entry).
pub fn load_str(path: &Path, text: &str, options: &LoadOptions) -> Result<JobFile> {
    let raw: RawFile = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    let mut overrides = RawJob::default();
    for item in &options.overrides {
        let (key, value) =
            item.split_once('=').ok_or_else(|| Error::Settings(format!("--set {item}: expected KEY=VALUE")))?;
        let doc = format!("{} = {}", key.trim(), value.trim());
        let one: RawJob = toml::from_str(&doc)
            .or_else(|_| toml::from_str(&format!("{} = {:?}", key.trim(), value.trim())))
            .map_err(|e: toml::de::Error| Error::Settings(format!("--set {item}: {}", e.message().trim())))?;
        overrides = overrides.merged(&one);
    }
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let out_dir = match (&options.out_dir, &raw.out_dir) {
        (Some(dir), _) => Some(tidy(dir)),
        (None, Some(dir)) => Some(tidy(&base.join(dir))),
        (None, None) => None,
    };
    let out_base = out_dir.clone().unwrap_or_else(|| base.clone());
    let mut jobs = Vec::new();
    if raw.job.is_empty() {
        return Err(Error::Job { path: path.to_path_buf(), message: "the file has no [[job]] entries".into() });
    }
    for (index, entry) in raw.job.iter().enumerate() {
        let merged = raw.defaults.merged(entry).merged(&overrides);
        let fail = |message: String| Error::Job {
            path: path.to_path_buf(),
            message: format!("job {} ({}): {message}", index + 1, entry.name.as_deref().unwrap_or("unnamed")),
        };
        jobs.extend(expand(&merged, &base, &out_base).map_err(fail)?);
    }
    check_outputs(path, &jobs)?;
    Ok(JobFile { jobs, out_dir })
}

/// Refuses two jobs writing one file, and outputs that would overwrite an input.
fn check_outputs(path: &Path, jobs: &[Job]) -> Result<()> {
    let mut seen: Vec<(PathBuf, &str)> = Vec::new();
    for job in jobs {
        for out in job.outputs() {
            if out == job.scene || out == path {
                return Err(Error::Job {
                    path: path.to_path_buf(),
                    message: format!("job '{}': output {} is an input", job.name, out.display()),
                });
            }
            if let Some((_, other)) = seen.iter().find(|(p, _)| *p == out) {
                return Err(Error::Job {
                    path: path.to_path_buf(),
                    message: format!("jobs '{other}' and '{}' both write {}", job.name, out.display()),
                });
            }
            seen.push((out, &job.name));
        }
    }
    Ok(())
}

/// Turns one merged entry into its jobs (several for a sweep).
fn expand(raw: &RawJob, base: &Path, out_base: &Path) -> std::result::Result<Vec<Job>, String> {
    let name = raw.name.clone().ok_or("missing required key 'name'")?;
    let scene = raw.scene.clone().ok_or("missing required key 'scene'")?;
    let bounces = raw.bounces.clone().unwrap_or(OneOrMany::One(Bounces(0))).values();
    let weights = raw.weight.clone().unwrap_or(OneOrMany::One(Weight(0.0))).values();
    let samples: Vec<Option<i64>> = match &raw.samples {
        None => vec![None],
        Some(list) => list.values().into_iter().map(Some).collect(),
    };
    let combos: Vec<(u32, f32, Option<i64>)> = bounces
        .iter()
        .flat_map(|&Bounces(b)| weights.iter().map(move |&Weight(w)| (b, w)))
        .flat_map(|(b, w)| samples.iter().map(move |&n| (b, w, n)))
        .collect();
    if combos.is_empty() {
        return Err("a sweep list is empty".into());
    }
    let sweep = combos.len() > 1;
    if let Some(suffix) = &raw.suffix
        && suffix.len() != combos.len()
    {
        return Err(format!("'suffix' has {} names but the sweep has {} jobs", suffix.len(), combos.len()));
    }
    let named_by_suffix = name.contains("{suffix}") && raw.suffix.is_some();
    let named_by_value = ["{bounces}", "{weight}", "{samples}"].iter().any(|key| name.contains(key));
    if sweep && !named_by_suffix && !named_by_value {
        return Err(
            "a sweep needs '{suffix}' (with a suffix list), '{bounces}', '{weight}' or '{samples}' in its name".into(),
        );
    }
    combos
        .iter()
        .enumerate()
        .map(|(i, &(b, w, n))| {
            let suffix = raw.suffix.as_ref().map_or(String::new(), |s| s[i].clone());
            let expand_name = |s: &str| {
                s.replace("{suffix}", &suffix)
                    .replace("{bounces}", &b.to_string())
                    .replace("{weight}", &w.to_string())
                    .replace("{samples}", &n.unwrap_or(1).to_string())
            };
            let job_name = expand_name(&name);
            let outputs = |s: &str| tidy(&out_base.join(expand_name(s).replace("{name}", &job_name)));
            resolve(raw, job_name.clone(), tidy(&base.join(&scene)), (b, w, n), &outputs)
        })
        .collect()
}

fn resolve(
    raw: &RawJob,
    name: String,
    scene: PathBuf,
    (bounces, weight, samples): (u32, f32, Option<i64>),
    outputs: &dyn Fn(&str) -> PathBuf,
) -> std::result::Result<Job, String> {
    let Size { width, height } = raw.size.ok_or("missing required key 'size'")?;
    let settings = RenderSettings {
        shadows: raw.shadows.unwrap_or(false),
        bounces,
        weight,
        weight_norm: raw.weight_norm.unwrap_or_default(),
        shade_back: raw.shade_back.unwrap_or(false),
        specular: raw.specular.unwrap_or_default(),
        samples: sampler::resolve_samples(samples, raw.sampler)?,
        sampler: raw.sampler.unwrap_or_default(),
        filter: raw.filter.map(|f| f.resolve()).transpose()?.unwrap_or_default(),
    };
    let exr_passes = match &raw.passes {
        None => PassSet::BEAUTY,
        Some(PassList::Keyword(AllPasses::All)) => PassSet::all(),
        Some(PassList::List(list)) => list.iter().copied().chain([Aov::Beauty]).collect(),
    };
    let exr_table = raw.exr.as_ref().map(RawExrSpec::table).unwrap_or_default();
    let exr = exr_table.path.as_deref().map(outputs);
    let ldr: Vec<PathBuf> = raw.ldr.clone().unwrap_or_default().iter().map(|s| outputs(s)).collect();
    if let Some(bad) = ldr.iter().find(|p| LdrFormat::from_path(p).is_err()) {
        return Err(format!("ldr output {} must end in .tga or .png", bad.display()));
    }
    if exr.is_none() && ldr.is_empty() {
        return Err("the job writes nothing: give 'exr' or 'ldr'".into());
    }
    let tonemap = resolve_tonemap(raw.tonemap.as_ref().unwrap_or(&RawTonemap::default()))?;
    let previews = resolve_previews(raw, &name, exr.as_ref().or(ldr.first()), tonemap)?;
    Ok(Job {
        name,
        scene,
        width,
        height,
        settings,
        exr_passes,
        exr,
        exr_settings: ExrSettings {
            float: exr_table.float.unwrap_or(false),
            multipart: exr_table.multipart.unwrap_or(false),
            compression: exr_table.compression.unwrap_or(ExrCompression::Zip),
        },
        ldr,
        tonemap,
        previews,
    })
}

fn resolve_tonemap(raw: &RawTonemap) -> std::result::Result<Tonemap, String> {
    let mut tm = match raw.preset {
        Some(TonemapPreset::Course) | None => Tonemap::course(),
        Some(TonemapPreset::Filmic) => {
            Tonemap { exposure: 0.0, operator: Operator::Aces, transfer: Transfer::Srgb, quantise: Quantise::Round }
        }
    };
    if let Some(e) = raw.exposure {
        if !e.is_finite() {
            return Err(format!("tonemap exposure {e} must be finite"));
        }
        tm.exposure = e;
    }
    tm.operator = raw.operator.unwrap_or(tm.operator);
    tm.transfer = raw.transfer.unwrap_or(tm.transfer);
    tm.quantise = raw.quantise.unwrap_or(tm.quantise);
    Ok(tm)
}

fn resolve_previews(
    raw: &RawJob,
    name: &str,
    beside: Option<&PathBuf>,
    tonemap: Tonemap,
) -> std::result::Result<Vec<Preview>, String> {
    let Some(list) = &raw.passes_ldr else { return Ok(Vec::new()) };
    let dir = beside.and_then(|p| p.parent()).map(Path::to_path_buf).unwrap_or_default();
    list.iter()
        .map(|&aov| {
            let mapping = match aov {
                Aov::Normal => match raw.normals.unwrap_or(NormalsPreview::Signed) {
                    NormalsPreview::Signed => PreviewMapping::NormalSigned,
                    NormalsPreview::Abs => PreviewMapping::NormalAbs,
                },
                Aov::Depth => {
                    let depth = raw.depth.unwrap_or_default();
                    let (near, far) = (
                        depth.near.ok_or("a Z preview needs depth.near")?,
                        depth.far.ok_or("a Z preview needs depth.far")?,
                    );
                    if !(far > near) {
                        return Err(format!("depth.far ({far}) must be greater than depth.near ({near})"));
                    }
                    PreviewMapping::Depth { near, far }
                }
                Aov::Shadow => PreviewMapping::Grey,
                _ => PreviewMapping::Tonemap(tonemap),
            };
            Ok(Preview { aov, path: dir.join(format!("{name}.{}.png", aov.name())), mapping })
        })
        .collect()
}
