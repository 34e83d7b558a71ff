//! Resolution: one job's merged [`RawJob`] (a single value per swept key) becomes a
//! checked [`Job`]. Every setting is validated here and only here, whichever road it
//! came by (job file, `--set`, `tradeoff --vary`, course flags), and every error names
//! the place that set the value.

use super::paths::{self, Claims, Inputs, tidy};
use super::raw::{RawJob, Setting};
use super::tables::{AdaptiveSpec, NormalsStyle, PassList, PreviewSpec};
use super::value::Choice as _;
use super::{Job, Preview};
use crate::aov::{Aov, PassSet};
use crate::error::{Error, Origin, Problem, nearest};
use crate::output::{ExrCompression, ExrSettings, PreviewMapping};
use crate::sampler;
use crate::settings::{Adaptive, RenderSettings};
use std::path::{Path, PathBuf};

/// Where a job's paths resolve, and how strictly.
#[derive(Debug, Clone, Copy)]
pub struct Place<'a> {
    /// The job file, if the job came from one (an input no output may replace).
    pub job_file: Option<&'a Path>,
    /// The folder relative scene paths resolve against.
    pub base: &'a Path,
    /// The folder relative outputs resolve against.
    pub out_base: &'a Path,
    /// Paths as the user typed them on a command line: no placeholders, no tidying,
    /// no output folder to stay inside (the course command line).
    pub literal: bool,
}

/// The value of a setting, if any layer set it.
fn get<T: Clone>(setting: &Option<Setting<T>>) -> Option<T> {
    setting.as_ref().map(|s| s.value.clone())
}

/// The origin of a setting, or of the entry when no layer set it.
fn origin_of<T>(setting: &Option<Setting<T>>, entry: &Origin) -> Origin {
    setting.as_ref().map_or_else(|| entry.clone(), |s| s.origin.clone())
}

/// A required setting's value, or "missing required key" at the entry.
fn required<T: Clone>(setting: &Option<Setting<T>>, key: &str, entry: &Origin) -> Result<T, Error> {
    get(setting).ok_or_else(|| Error::setting(entry.clone(), Problem::Missing(key.into())))
}

/// The shading settings of one job.
pub fn render_settings(raw: &RawJob, entry: &Origin) -> Result<RenderSettings, Error> {
    let sampler = get(&raw.sampler).unwrap_or_default();
    let samples = raw.samples.as_ref().and_then(|s| s.value.first().copied()).map_or(1, |s| s.0);
    sampler::check(sampler, samples).map_err(|rule| {
        let at = if raw.samples.is_some() { origin_of(&raw.samples, entry) } else { origin_of(&raw.sampler, entry) };
        Error::setting(at, Problem::Malformed(rule))
    })?;
    Ok(RenderSettings {
        shadows: get(&raw.shadows).unwrap_or(false),
        bounces: raw.bounces.as_ref().and_then(|s| s.value.first().copied()).map_or(0, |b| b.0),
        weight: raw.weight.as_ref().and_then(|s| s.value.first().copied()).map_or(0.0, |w| w.0),
        weight_norm: get(&raw.weight_norm).unwrap_or_default(),
        shade_back: get(&raw.shade_back).unwrap_or(false),
        specular: get(&raw.specular).unwrap_or_default(),
        samples,
        sampler,
        filter: get(&raw.filter).unwrap_or_default(),
        adaptive: adaptive(raw, entry)?,
    })
}

/// Adaptive sampling with its target, if on; a target without it, or adaptive
/// sampling with neither a threshold nor a target, is refused.
fn adaptive(raw: &RawJob, entry: &Origin) -> Result<Option<Adaptive>, Error> {
    let target = get(&raw.target);
    let Some(AdaptiveSpec::On(adaptive)) = get(&raw.adaptive) else {
        if target.is_some() {
            let rule = "target needs adaptive sampling: set adaptive = { min = …, max = … }".to_string();
            return Err(Error::setting(origin_of(&raw.target, entry), Problem::Malformed(rule)));
        }
        return Ok(None);
    };
    if adaptive.threshold.is_none() && target.is_none() {
        let rule = "adaptive needs a threshold (adaptive.threshold) or a target (target = { rmse = … })".to_string();
        return Err(Error::setting(origin_of(&raw.adaptive, entry), Problem::Malformed(rule)));
    }
    Ok(Some(Adaptive { target: target.unwrap_or_default(), ..adaptive }))
}

/// The passes of the EXR: "all" adds the sampler's passes to an adaptive render; a
/// sampler pass named for a fixed-count render is refused.
fn exr_passes(raw: &RawJob, entry: &Origin, settings: &RenderSettings) -> Result<PassSet, Error> {
    let adaptive = settings.adaptive.is_some();
    let passes = match get(&raw.passes) {
        None => PassSet::BEAUTY,
        Some(PassList::All) if adaptive => PassSet::all().iter().chain(Aov::SAMPLER).collect(),
        Some(PassList::All) => PassSet::all(),
        Some(PassList::Named(list)) => list.iter().copied().chain([Aov::Beauty]).collect(),
    };
    let previews = raw.passes_ldr.iter().flat_map(|list| list.value.iter().map(|p| (p.pass, p.origin.clone())));
    let named = passes.iter().map(|a| (a, origin_of(&raw.passes, entry))).chain(previews);
    for (aov, origin) in named {
        if !adaptive && Aov::SAMPLER.contains(&aov) {
            let rule = format!("the pass '{}' is made by adaptive sampling: set adaptive = {{ … }}", aov.name());
            return Err(Error::setting(origin, Problem::Malformed(rule)));
        }
    }
    Ok(passes)
}

/// The error estimate drawn white in a `noise` preview when the job sets no threshold
/// (only a target): the threshold most jobs use.
pub const NOISE_PREVIEW_WHITE: f32 = 0.01;

/// The placeholders a job's name and outputs may hold.
pub const PLACEHOLDERS: &[&str] = &["name", "suffix", "bounces", "weight", "samples"];

/// Replaces `{placeholder}`s in `text` (the value of `key`). A brace that opens no
/// `{word}` is kept as written; an unknown word is an error naming the known ones.
pub fn expand(text: &str, key: &str, vars: &[(&str, String)], origin: &Origin) -> Result<String, Error> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        let word_len = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
        if word_len == 0 || !after[word_len..].starts_with('}') {
            out.push('{');
            rest = after;
            continue;
        }
        let word = &after[..word_len];
        let Some((_, value)) = vars.iter().find(|(k, _)| *k == word) else {
            let known: Vec<&str> = vars.iter().map(|(k, _)| *k).collect();
            let problem = Problem::UnknownPlaceholder {
                key: key.into(),
                text: text.into(),
                found: word.into(),
                suggestion: nearest(word, known.iter().copied()).map(|k| format!("{{{k}}}")),
                known: known.iter().map(|k| k.to_string()).collect(),
            };
            return Err(Error::setting(origin.clone(), problem));
        };
        out.push_str(value);
        rest = &after[word_len + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Resolves one job. `suffix` is this job's entry of the sweep's suffix list; outputs
/// are checked against `claims` (no file written twice) and the job's inputs.
pub fn resolve(
    raw: &RawJob,
    entry: &Origin,
    suffix: Option<&str>,
    place: &Place<'_>,
    claims: &mut Claims,
) -> Result<Job, Error> {
    let settings = render_settings(raw, entry)?;
    let mut vars = vec![
        ("suffix", suffix.unwrap_or_default().to_string()),
        ("bounces", settings.bounces.to_string()),
        ("weight", settings.weight.to_string()),
        ("samples", settings.samples.to_string()),
    ];
    let name_text = required(&raw.name, "name", entry)?;
    let name_origin = origin_of(&raw.name, entry);
    let name = if place.literal { name_text } else { expand(&name_text, "name", &vars, &name_origin)? };
    paths::check_name("name", &name, &name_origin)?;
    vars.push(("name", name.clone()));
    let resolved = resolve_named(raw, entry, place, claims, settings, &vars);
    // A course command line is one job: its flags say enough without the job's name.
    if place.literal { resolved } else { resolved.map_err(|e| e.in_job(&name)) }
}

fn resolve_named(
    raw: &RawJob,
    entry: &Origin,
    place: &Place<'_>,
    claims: &mut Claims,
    settings: RenderSettings,
    vars: &[(&str, String)],
) -> Result<Job, Error> {
    let name = vars.iter().find(|(k, _)| *k == "name").map(|(_, v)| v.clone()).unwrap_or_default();
    let scene_text = required(&raw.scene, "scene", entry)?;
    paths::check_name("scene", &scene_text, &origin_of(&raw.scene, entry))?;
    let scene = if place.literal { PathBuf::from(&scene_text) } else { tidy(&place.base.join(&scene_text)) };
    let size = required(&raw.size, "size", entry)?;
    let outputs = Outputs { raw, place, vars, name: &name, allow_outside: get(&raw.allow_outside_out_dir) };
    let (exr, ldr) = outputs.images(entry)?;
    let tonemap = get(&raw.tonemap).unwrap_or_default();
    let previews = outputs.previews(exr.as_ref().or(ldr.first()), PreviewMapping::Tonemap(tonemap), &settings)?;
    let exr_settings = exr_settings(raw, entry)?;
    let exr_passes = exr_passes(raw, entry, &settings)?;
    let job = Job {
        name,
        scene,
        scene_as_given: scene_text,
        width: size.width,
        height: size.height,
        settings,
        transparent_background: get(&raw.transparent_background).unwrap_or(false),
        exr_passes,
        exr,
        exr_settings,
        ldr,
        tonemap,
        previews,
        metadata: get(&raw.metadata).unwrap_or_default(),
    };
    job.check_size().map_err(|problem| Error::setting(origin_of(&raw.size, entry), problem))?;
    check_outputs(&job, raw, entry, place, claims)?;
    Ok(job)
}

/// The `exr` table's storage settings; a `zip_level` with a compression that is not
/// zlib is refused rather than ignored.
fn exr_settings(raw: &RawJob, entry: &Origin) -> Result<ExrSettings, Error> {
    let table = get(&raw.exr).unwrap_or_default();
    let compression = table.compression.unwrap_or(ExrCompression::Zip);
    if let Some(level) = table.zip_level
        && !matches!(compression, ExrCompression::Zip | ExrCompression::Zips)
    {
        let text = format!(
            "exr: zip_level {} applies to compression \"zip\" and \"zips\", not \"{}\"",
            level.get(),
            compression.choice_name()
        );
        return Err(Error::setting(origin_of(&raw.exr, entry), Problem::Malformed(text)));
    }
    Ok(ExrSettings {
        float: table.float.unwrap_or(false),
        multipart: table.multipart.unwrap_or(false),
        compression,
        zip_level: table.zip_level.unwrap_or_default(),
    })
}

/// Refuses an output that is the job's scene or its job file, or one that another
/// output (of this job or an earlier one) already writes.
fn check_outputs(job: &Job, raw: &RawJob, entry: &Origin, place: &Place<'_>, claims: &mut Claims) -> Result<(), Error> {
    let mut inputs = Inputs::default();
    inputs.add(&job.scene, "the scene");
    if let Some(file) = place.job_file {
        inputs.add(file, "the job file");
    }
    let exr = job.exr.iter().map(|p| (p, "exr", origin_of(&raw.exr, entry)));
    let ldr = job.ldr.iter().map(|p| (p, "ldr", origin_of(&raw.ldr, entry)));
    let specs = raw.passes_ldr.iter().flat_map(|list| list.value.iter());
    let previews = job.previews.iter().zip(specs).map(|(p, spec)| (&p.path, "passes_ldr", spec.origin.clone()));
    for (path, key, origin) in exr.chain(ldr).chain(previews) {
        inputs.check(path, &origin)?;
        let writer = match &origin {
            Origin::Flag(flag) if place.literal => flag.clone(),
            _ => format!("job '{}' ({key})", job.name),
        };
        claims.claim(path, &writer, &origin)?;
    }
    Ok(())
}

/// How one job's output paths are made: placeholders, the output folder, extensions.
struct Outputs<'a> {
    raw: &'a RawJob,
    place: &'a Place<'a>,
    vars: &'a [(&'a str, String)],
    name: &'a str,
    allow_outside: Option<bool>,
}

impl Outputs<'_> {
    /// The EXR and the tonemapped images; at least one of them.
    fn images(&self, entry: &Origin) -> Result<(Option<PathBuf>, Vec<PathBuf>), Error> {
        let exr = match get(&self.raw.exr).and_then(|e| e.path) {
            Some(text) => Some(self.path("exr", &text, &origin_of(&self.raw.exr, entry), &[".exr"])?),
            None => None,
        };
        let ldr_origin = origin_of(&self.raw.ldr, entry);
        let ldr = get(&self.raw.ldr).unwrap_or_default();
        let ldr: Vec<PathBuf> =
            ldr.iter().map(|text| self.path("ldr", text, &ldr_origin, &[".tga", ".png"])).collect::<Result<_, _>>()?;
        if exr.is_none() && ldr.is_empty() {
            return Err(Error::setting(entry.clone(), Problem::WritesNothing));
        }
        Ok((exr, ldr))
    }

    /// The output `text` of `key`, expanded, resolved and checked.
    fn path(&self, key: &str, text: &str, origin: &Origin, extensions: &[&str]) -> Result<PathBuf, Error> {
        paths::check_name(key, text, origin)?;
        let path = if self.place.literal {
            PathBuf::from(text)
        } else {
            let expanded = expand(text, key, self.vars, origin)?;
            paths::check_name(key, &expanded, origin)?;
            tidy(&self.place.out_base.join(expanded))
        };
        // By the path's own extension: a file named `.exr` (a name ending in `/`
        // before `{name}.exr`) has none.
        let extension = path.extension().and_then(|e| e.to_str()).map(|e| format!(".{}", e.to_lowercase()));
        if !extension.is_some_and(|e| extensions.contains(&e.as_str())) {
            let expected = extensions.join(" or ");
            let what = if self.place.literal { "output".to_string() } else { format!("{key} output") };
            return Err(Error::setting(origin.clone(), Problem::BadExtension { what, path, expected }));
        }
        if !self.place.literal && self.allow_outside != Some(true) {
            paths::confine(&path, self.place.out_base, key, origin)?;
        }
        Ok(path)
    }

    /// The 8-bit previews; a preview without a path goes beside `beside` as
    /// `{name}.PASS.png`.
    fn previews(
        &self,
        beside: Option<&PathBuf>,
        colour: PreviewMapping,
        settings: &RenderSettings,
    ) -> Result<Vec<Preview>, Error> {
        let Some(list) = &self.raw.passes_ldr else { return Ok(Vec::new()) };
        let dir = beside.and_then(|p| p.parent()).map(Path::to_path_buf).unwrap_or_default();
        list.value.iter().map(|spec| self.preview(spec, &dir, colour, settings)).collect()
    }

    fn preview(
        &self,
        spec: &PreviewSpec,
        dir: &Path,
        colour: PreviewMapping,
        settings: &RenderSettings,
    ) -> Result<Preview, Error> {
        let origin = &spec.origin;
        let mapping = match spec.pass {
            Aov::Normal => match get(&self.raw.normals).unwrap_or_default() {
                NormalsStyle::Signed => PreviewMapping::NormalSigned,
                NormalsStyle::Abs => PreviewMapping::NormalAbs,
            },
            Aov::Depth => {
                let depth = get(&self.raw.depth).ok_or_else(|| {
                    Error::setting(origin.clone(), Problem::Missing("depth (the Z preview's range)".into()))
                })?;
                PreviewMapping::Depth { near: depth.near, far: depth.far }
            }
            Aov::Shadow => PreviewMapping::Grey { white: 1.0 },
            // White where a pixel took `max` samples, or its error is still at the
            // threshold (the colour tonemap made both white nearly everywhere).
            Aov::Samples => PreviewMapping::Grey { white: settings.adaptive.map_or(1, |a| a.max) as f32 },
            Aov::Noise => PreviewMapping::Grey {
                white: settings.adaptive.and_then(|a| a.threshold).unwrap_or(NOISE_PREVIEW_WHITE),
            },
            _ => colour,
        };
        let path = match &spec.path {
            Some(text) => self.path("passes_ldr", text, origin, &[".tga", ".png"])?,
            None => {
                let path = tidy(&dir.join(format!("{}.{}.png", self.name, spec.pass.name())));
                if !self.place.literal && self.allow_outside != Some(true) {
                    paths::confine(&path, self.place.out_base, "passes_ldr", origin)?;
                }
                path
            }
        };
        Ok(Preview { aov: spec.pass, path, mapping })
    }
}
