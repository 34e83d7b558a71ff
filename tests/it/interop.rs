//! Our EXRs through real readers: OpenEXR's `exrheader`, OpenImageIO's `oiiotool`,
//! and Python's `OpenEXR`. Under CI (`CI=true`) a missing tool fails the test;
//! elsewhere the test says it skipped.

use crate::harness::*;
use raytracer::cryptomatte::Layer;
use std::path::Path;
use std::process::Command;

/// Runs a tool, or returns `None` (skip) when it is not installed outside CI.
pub fn tool(program: &str, args: &[&str]) -> Option<std::process::Output> {
    match Command::new(program).args(args).output() {
        Ok(out) => Some(out),
        Err(e) => {
            assert!(std::env::var("CI").as_deref() != Ok("true"), "{program} is required in CI: {e}");
            println!("SKIPPED: {program} not found ({e})");
            None
        }
    }
}

fn render_gem(dir: &Path, passes: &str, float: bool) -> std::path::PathBuf {
    render_gem_with(dir, passes, &format!("float = {float}"))
}

/// The gem with `exr` table keys `exr_keys` (besides its path).
fn render_gem_with(dir: &Path, passes: &str, exr_keys: &str) -> std::path::PathBuf {
    let scene = repo("scenes/course/scene4_14_faceted_gem.txt");
    let text = format!(
        "[[job]]\nname = \"gem\"\nscene = {:?}\nsize = [64, 48]\nshadows = true\nbounces = 3\nshade_back = true\n\
         passes = {passes}\nexr = {{ path = \"{{name}}.exr\", {exr_keys} }}\n",
        scene.to_str().unwrap()
    );
    std::fs::write(dir.join("gem.toml"), text).unwrap();
    raytracer_ok(dir, &["render", "gem.toml"]);
    dir.join("gem.exr")
}

/// The channels (name, type) an EXR should hold for these passes.
fn expected_channels(passes: &[raytracer::aov::Aov], float: bool) -> Vec<(String, &'static str)> {
    let mut out: Vec<(String, &'static str)> = passes
        .iter()
        .flat_map(|aov| {
            aov.channels().iter().map(move |c| (c.to_string(), if float || aov.is_float() { "float" } else { "half" }))
        })
        .collect();
    out.sort();
    out
}

#[test]
fn exrheader_and_oiiotool_list_exactly_our_channels() {
    use raytracer::aov::Aov;
    let dir = scratch();
    let exr = render_gem(dir.path(), "[\"direct\", \"shadow\", \"N\", \"Z\"]", false);
    let expected = expected_channels(&[Aov::Beauty, Aov::Direct, Aov::Shadow, Aov::Normal, Aov::Depth], false);
    let Some(out) = tool("exrheader", &[exr.to_str().unwrap()]) else { return };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "exrheader failed: {text}");
    let mut listed: Vec<(String, &'static str)> = text
        .lines()
        .filter_map(|l| {
            let (name, rest) = l.trim().split_once(", ")?;
            let ty = if rest.starts_with("16-bit floating-point") {
                "half"
            } else if rest.starts_with("32-bit floating-point") {
                "float"
            } else {
                return None;
            };
            Some((name.to_string(), ty))
        })
        .collect();
    listed.sort();
    assert_eq!(listed, expected, "exrheader:\n{text}");
    for needle in
        ["compression (type compression): zip", "raytracer/bounces", "raytracer/scene", "chromaticities", "software"]
    {
        assert!(text.contains(needle), "exrheader lacks {needle}:\n{text}");
    }

    let Some(out) = tool("oiiotool", &["--info", "-v", exr.to_str().unwrap()]) else { return };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "oiiotool failed: {text}");
    let list = text.lines().find_map(|l| l.trim().strip_prefix("channel list: ")).expect("channel list line");
    let mut listed: Vec<(String, &'static str)> = list
        .split(", ")
        .map(|item| {
            let (name, ty) = item.split_once(" (").unwrap();
            (name.to_string(), if ty.starts_with("half") { "half" } else { "float" })
        })
        .collect();
    listed.sort();
    assert_eq!(listed, expected, "oiiotool:\n{text}");
    assert!(text.contains("oiio:ColorSpace: \"Linear\""), "{text}");
    assert!(text.contains("raytracer/bounces: 3"), "{text}");
}

#[test]
fn python_openexr_reads_our_values_bit_for_bit() {
    // Every channel in float, and the default float/half layout at zlib's fastest and
    // smallest levels.
    for exr_keys in ["float = true", "zip_level = 1", "zip_level = 9"] {
        let dir = scratch();
        let exr = render_gem_with(dir.path(), "\"all\"", exr_keys);
        if !python_reads_the_same_values(dir.path(), &exr, exr_keys) {
            return;
        }
    }
}

/// True if Python's OpenEXR read every channel of `exr` with our values, bit for bit;
/// false if it is not installed (outside CI).
fn python_reads_the_same_values(dir: &Path, exr: &Path, what: &str) -> bool {
    let dump = dir.join("dump");
    std::fs::create_dir(&dump).unwrap();
    let script = "import sys, OpenEXR\n\
        f = OpenEXR.File(sys.argv[1], separate_channels=True)\n\
        for name, ch in f.channels().items():\n\
        \x20   open(sys.argv[2] + '/' + name, 'wb').write(ch.pixels.astype('<f4').tobytes())\n";
    let Some(out) = tool("python3", &["-c", script, exr.to_str().unwrap(), dump.to_str().unwrap()]) else {
        return false;
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() && stderr.contains("No module named") {
        assert!(std::env::var("CI").as_deref() != Ok("true"), "Python OpenEXR is required in CI: {stderr}");
        println!("SKIPPED: Python OpenEXR not installed");
        return false;
    }
    assert!(out.status.success(), "python failed ({what}): {stderr}");
    let ours = load(exr);
    assert_eq!(std::fs::read_dir(&dump).unwrap().count(), ours.channels.len(), "{what}");
    for channel in &ours.channels {
        let bytes = std::fs::read(dump.join(&channel.name)).unwrap();
        let theirs: Vec<f32> = bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        assert_eq!(theirs.len(), channel.data.len(), "{what}: {}", channel.name);
        let same = theirs.iter().zip(&channel.data).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "{what}: {}: Python reads other values", channel.name);
    }
    println!("Python OpenEXR read {} channels equal to ours ({what})", ours.channels.len());
    true
}

#[test]
fn oiiotool_converts_rgb_to_png_without_complaint() {
    let dir = scratch();
    let exr = render_gem(dir.path(), "[\"direct\"]", false);
    let png = dir.path().join("gem.png");
    let Some(out) = tool("oiiotool", &[exr.to_str().unwrap(), "--ch", "R,G,B", "-o", png.to_str().unwrap()]) else {
        return;
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && stderr.trim().is_empty(), "oiiotool: {stderr}");
    let image = load(&png);
    assert_eq!((image.width, image.height), (64, 48));
}

/// Renders the gem into `dir` as job `name` from a copy of the scene called
/// `scene_name`, with `exr` as the EXR table; returns the EXR's path.
fn render_named(dir: &Path, name: &str, scene_name: &str, exr: &str) -> std::path::PathBuf {
    std::fs::copy(repo("scenes/course/scene4_14_faceted_gem.txt"), dir.join(scene_name)).unwrap();
    std::fs::copy(repo("scenes/course/diamond.obj"), dir.join("diamond.obj")).unwrap();
    let text = format!(
        "[[job]]\nname = {name:?}\nscene = {scene_name:?}\nsize = [16, 12]\npasses = [\"direct\"]\nexr = {exr}\n"
    );
    std::fs::write(dir.join("jobs.toml"), text).unwrap();
    raytracer_ok(dir, &["render", "jobs.toml"]);
    dir.join(format!("{name}.exr"))
}

/// Issue 12, defect 1: text outside Latin-1 used to panic (exit 101). Text
/// attributes are stored as UTF-8 bytes; every reader gives the name back.
#[test]
fn unicode_job_names_and_scene_paths_read_back_in_every_reader() {
    let dir = scratch();
    let exr = render_named(dir.path(), "日本", "場景.txt", "\"{name}.exr\"");
    let path = exr.to_str().unwrap();
    let Some(out) = tool("exrheader", &[path]) else { return };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "exrheader: {text}");
    assert!(text.contains("raytracer/job (type string): \"日本\""), "{text}");
    assert!(text.contains("raytracer/scene (type string): \"場景.txt\""), "{text}");
    // A single part has no name and no chunk count (exrheader adds `type` itself).
    assert!(!text.contains("name (type string)") && !text.contains("chunkCount"), "{text}");

    let Some(out) = tool("oiiotool", &["--info", "-v", path]) else { return };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("raytracer/job: \"日本\"") && text.contains("raytracer/scene: \"場景.txt\""), "{text}");

    let script = "import sys, OpenEXR\nh = OpenEXR.File(sys.argv[1]).header()\n\
        print(h['raytracer/job'], h['raytracer/scene'], 'name' in h, 'chunkCount' in h)\n";
    let Some(out) = tool("python3", &["-c", script, path]) else { return };
    let stderr = String::from_utf8_lossy(&out.stderr);
    if stderr.contains("No module named") && std::env::var("CI").as_deref() != Ok("true") {
        println!("SKIPPED: Python OpenEXR not installed");
        return;
    }
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "日本 場景.txt False False", "{stderr}");
}

/// Multi-part files: one part per layer, named after it (`rgba` for the top
/// level), each with `name`, `type` and `chunkCount`; channels keep full names.
#[test]
fn multi_part_files_name_their_parts_for_every_reader() {
    let dir = scratch();
    let exr = render_named(dir.path(), "parts", "gem.txt", "{ path = \"{name}.exr\", multipart = true }");
    let path = exr.to_str().unwrap();
    let Some(out) = tool("exrheader", &[path]) else { return };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "exrheader: {text}");
    for needle in ["name (type string): \"rgba\"", "name (type string): \"direct\"", "chunkCount (type int): 1"] {
        assert!(text.contains(needle), "exrheader lacks {needle}:\n{text}");
    }
    let Some(out) = tool("oiiotool", &["--info", "-v", "-a", path]) else { return };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("oiio:subimagename: \"direct\"") && text.contains("direct.R"), "{text}");

    let script = "import sys, OpenEXR\nf = OpenEXR.File(sys.argv[1], separate_channels=True)\n\
        print([(p.name(), sorted(p.channels)) for p in f.parts])\n";
    let Some(out) = tool("python3", &["-c", script, path]) else { return };
    let stderr = String::from_utf8_lossy(&out.stderr);
    if stderr.contains("No module named") && std::env::var("CI").as_deref() != Ok("true") {
        println!("SKIPPED: Python OpenEXR not installed");
        return;
    }
    let expected = "[('rgba', ['A', 'B', 'G', 'R']), ('direct', ['direct.B', 'direct.G', 'direct.R'])]";
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), expected, "{stderr}");
}

/// What cryptomatte-api (an independent decoder, from PyPI) makes of each file named
/// after the first argument: per Cryptomatte layer, the manifest's names, the levels
/// it reads, how many pixels have two or more non-zero masks, and the sum of all the
/// layer's masks, written beside the file as `FILE.LAYER.sum` (f32, rows top first).
const CRYPTOMATTE_SCRIPT: &str = "import sys, json, numpy as np, cryptomatte_api as c
out = {}
for path in sys.argv[1:]:
    for m in c.Cryptomatte.load(path):
        md = m.metadata()
        masks = m.masks()
        stack = np.stack(list(masks.values()))
        open(path + '.' + md.name() + '.sum', 'wb').write(stack.sum(axis=0).astype('<f4').tobytes())
        shared = int(((stack > 0).sum(axis=0) >= 2).sum())
        out[path + '|' + md.name()] = {'names': sorted(md.manifest().names()), 'levels': m.num_levels(), 'shared': shared}
print(json.dumps(out))
";

/// Renders the 27 seed jobs antialiased (4 jittered samples, tent 1.5) with every pass
/// as float, into `dir/opaque` and `dir/transparent`.
fn seed_renders(dir: &Path) {
    for (mode, transparent) in [("opaque", false), ("transparent", true)] {
        let out = dir.join(mode);
        let sets = [
            "passes=\"all\"".to_string(),
            "samples=4".into(),
            "sampler=\"jittered\"".into(),
            "filter={kind=\"tent\",radius=1.5}".into(),
            "exr={path=\"{name}.exr\",float=true}".into(),
            format!("transparent_background={transparent}"),
        ];
        let mut args = vec!["render", "configs/assignment4.toml", "--quiet", "--out-dir", out.to_str().unwrap()];
        for set in &sets {
            args.extend(["--set", set.as_str()]);
        }
        raytracer_ok(&root(), &args);
    }
}

/// Issue 13: cryptomatte-api loads our files, names every object and material of each
/// scene, and its masks add up to the coverage (the transparent render's A, the same
/// samples in both modes) within 0.02 on every pixel; antialiased edges use a second
/// level. Skipped (with the reason) only where Python or cryptomatte-api is missing
/// outside CI; `.ci/run` installs both.
#[test]
fn cryptomatte_api_decodes_every_object_and_its_masks_add_up_to_the_coverage() {
    let dir = scratch();
    seed_renders(dir.path());
    let jobs = crate::compositing::seed_jobs();
    let base = dir.path();
    let files: Vec<String> = ["opaque", "transparent"]
        .iter()
        .flat_map(|mode| jobs.iter().map(move |j| base.join(mode).join(format!("{}.exr", j.name))))
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    let mut args = vec!["-c", CRYPTOMATTE_SCRIPT];
    args.extend(files.iter().map(String::as_str));
    let Some(out) = tool("python3", &args) else { return };
    let stderr = String::from_utf8_lossy(&out.stderr);
    if stderr.contains("No module named") {
        assert!(std::env::var("CI").as_deref() != Ok("true"), "cryptomatte-api is required in CI: {stderr}");
        println!("SKIPPED: {}", stderr.lines().last().unwrap_or("a Python module is missing"));
        return;
    }
    assert!(out.status.success(), "cryptomatte-api failed: {stderr}");
    let decoded: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut worst = [0.0f32; 2];
    let mut shared = [0u64; 2];
    for (m, mode) in ["opaque", "transparent"].iter().enumerate() {
        for job in &jobs {
            let desc = raytracer::scene::load(&job.scene).unwrap();
            let coverage = load(&dir.path().join("transparent").join(format!("{}.exr", job.name)));
            let coverage = coverage.channel("A").unwrap();
            let file = dir.path().join(mode).join(format!("{}.exr", job.name));
            for (layer, kind) in [("CryptoObject", Layer::Object), ("CryptoMaterial", Layer::Material)] {
                let key = format!("{}|{layer}", file.display());
                let found = &decoded[key.as_str()];
                let mut names = raytracer::cryptomatte::names(&desc, kind);
                names.sort();
                let listed: Vec<String> = serde_json::from_value(found["names"].clone()).unwrap();
                assert_eq!(listed, names, "{key}: the manifest as cryptomatte-api reads it");
                assert_eq!(found["levels"], 6, "{key}: three ranks of two levels");
                shared[m] += found["shared"].as_u64().unwrap();
                let bytes = std::fs::read(format!("{}.{layer}.sum", file.display())).unwrap();
                let sums = bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
                assert_eq!(bytes.len(), coverage.len() * 4, "{key}");
                for (i, (sum, a)) in sums.zip(coverage).enumerate() {
                    let error = (sum - a).abs();
                    assert!(error <= 0.02, "{key}: pixel {i}: masks add up to {sum}, coverage {a}");
                    worst[m] = worst[m].max(error);
                }
            }
        }
        println!(
            "{mode}: cryptomatte-api read 27 files × 2 layers; max |Σ masks − coverage| = {:e}; {} pixels with two or more ids",
            worst[m], shared[m]
        );
        assert!(shared[m] > 1000, "{mode}: antialiased edges should hold a second id ({} pixels)", shared[m]);
    }
}
