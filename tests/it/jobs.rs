//! Job files: sweeps, selection, overrides, previews, tonemapping, `check` and `info`.

use crate::harness::*;
use std::path::Path;

fn write_job(dir: &Path, body: &str) -> String {
    let scene = repo("scenes/course/scene4_04_reflective_sphere.txt");
    let text = format!("[defaults]\nsize = [40, 30]\nscene = {:?}\nshadows = true\n{body}", scene.to_str().unwrap());
    std::fs::write(dir.join("jobs.toml"), text).unwrap();
    "jobs.toml".to_string()
}

#[test]
fn sweep_expands_into_one_job_per_value_with_suffixes() {
    let dir = scratch();
    let jobs = write_job(
        dir.path(),
        "[[job]]\nname = \"s{suffix}\"\nbounces = [0, 1, 2]\nsuffix = [\"a\", \"b\", \"c\"]\nldr = [\"{name}.tga\"]\n",
    );
    let out = raytracer(dir.path(), &["check", &jobs]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    for (name, bounces) in [("sa", 0), ("sb", 1), ("sc", 2)] {
        assert!(stdout.contains(&format!("{name}: ")) && stdout.contains(&format!("bounces {bounces} ")), "{stdout}");
    }
    raytracer_ok(dir.path(), &["render", &jobs]);
    let a = std::fs::read(dir.path().join("sa.tga")).unwrap();
    let b = std::fs::read(dir.path().join("sb.tga")).unwrap();
    assert_ne!(a, b, "one bounce of reflection must change the image");
}

#[test]
fn sweep_names_can_use_the_swept_value() {
    let dir = scratch();
    let jobs = write_job(dir.path(), "[[job]]\nname = \"b{bounces}\"\nbounces = [0, 3]\nexr = \"{name}.exr\"\n");
    raytracer_ok(dir.path(), &["render", &jobs]);
    assert!(dir.path().join("b0.exr").exists() && dir.path().join("b3.exr").exists());
    let attributes = load(&dir.path().join("b3.exr")).attributes;
    assert!(attributes.iter().any(|(k, v)| k == "raytracer/bounces" && v.contains('3')), "{attributes:?}");
}

#[test]
fn samples_sweep_like_bounces_and_weight() {
    let dir = scratch();
    let body = "[[job]]\nname = \"s{samples}_b{bounces}\"\nsampler = \"jittered\"\nsamples = [1, 4]\nbounces = [0, 2]\nexr = \"{name}.exr\"\n";
    let jobs = write_job(dir.path(), body);
    raytracer_ok(dir.path(), &["render", &jobs]);
    for (samples, bounces) in [(1, 0), (4, 0), (1, 2), (4, 2)] {
        let path = dir.path().join(format!("s{samples}_b{bounces}.exr"));
        let attributes = load(&path).attributes;
        for (key, value) in [("raytracer/samples", samples), ("raytracer/bounces", bounces)] {
            assert!(attributes.iter().any(|(k, v)| k == key && v.contains(&value.to_string())), "{attributes:?}");
        }
    }
    let beauty = |name: &str| load(&dir.path().join(name)).channels[0].data.clone();
    assert_ne!(beauty("s1_b2.exr"), beauty("s4_b2.exr"), "4 jittered samples must change the edges");
    // A bad count in the list names its job.
    let jobs = write_job(dir.path(), &body.replace("[1, 4]", "[1, 0]"));
    let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["check", &jobs]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("job 1 (s{samples}_b{bounces}): samples 0 is outside 1..="), "{stderr}");
}

#[test]
fn job_selection_and_overrides_apply() {
    let dir = scratch();
    let jobs = write_job(
        dir.path(),
        "[[job]]\nname = \"one\"\nldr = [\"{name}.tga\"]\n\n[[job]]\nname = \"two\"\nldr = [\"{name}.tga\"]\n",
    );
    raytracer_ok(dir.path(), &["render", &jobs, "--job", "two", "--set", "size=[8, 6]", "--set", "specular=blinn"]);
    assert!(!dir.path().join("one.tga").exists());
    let two = load(&dir.path().join("two.tga"));
    assert_eq!((two.width, two.height), (8, 6));
    let out = raytracer(dir.path(), &["render", &jobs, "--job", "three"]);
    let (stderr, code) = stderr_and_code(&out);
    assert_eq!(code, 2);
    assert!(stderr.contains("no job named 'three'") && stderr.contains("one, two"), "{stderr}");
}

#[test]
fn out_dir_and_previews_land_where_named() {
    let dir = scratch();
    let jobs = write_job(
        dir.path(),
        "[[job]]\nname = \"p\"\nexr = \"{name}.exr\"\npasses = \"all\"\npasses_ldr = [\"N\", \"Z\", \"shadow\", \"direct\"]\ndepth = { near = 5, far = 20 }\n",
    );
    let out = dir.path().join("elsewhere");
    std::fs::create_dir(&out).unwrap();
    raytracer_ok(dir.path(), &["render", &jobs, "--out-dir", out.to_str().unwrap()]);
    for file in ["p.exr", "p.N.png", "p.Z.png", "p.shadow.png", "p.direct.png"] {
        assert!(out.join(file).exists(), "{file} missing");
    }
    let normals = load(&out.join("p.N.png"));
    // (n + 1) / 2: the background (n = 0) is mid-grey.
    assert!((normals.channel("R").unwrap()[0] - 127.0 / 255.0).abs() < 1e-6);
}

#[test]
fn tonemap_settings_change_the_ldr_but_not_the_exr() {
    let dir = scratch();
    let jobs = write_job(
        dir.path(),
        "[[job]]\nname = \"course\"\nexr = \"{name}.exr\"\nldr = [\"{name}.png\"]\n\n\
         [[job]]\nname = \"filmic\"\nexr = \"{name}.exr\"\nldr = [\"{name}.png\"]\ntonemap = { preset = \"filmic\", exposure = 1.0 }\n",
    );
    raytracer_ok(dir.path(), &["render", &jobs]);
    let (a, b) = (load(&dir.path().join("course.exr")), load(&dir.path().join("filmic.exr")));
    assert_eq!(a.channel("R"), b.channel("R"), "tonemapping must not touch the linear film");
    assert_ne!(
        std::fs::read(dir.path().join("course.png")).unwrap(),
        std::fs::read(dir.path().join("filmic.png")).unwrap()
    );
}

#[test]
fn info_lists_what_the_scene_holds() {
    let out = raytracer(&root(), &["info", "scenes/course/scene4_14_faceted_gem.txt"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    let closed = "closed surfaces: 110 of 110 bounded primitives";
    for needle in ["perspective, angle 15°", "110 triangles", "lights: 3", "materials: 2", "bounds", "BVH", closed] {
        assert!(text.contains(needle), "info lacks {needle}:\n{text}");
    }
}

#[test]
fn every_subcommand_has_help() {
    for args in [
        &["--help"][..],
        &["render", "--help"],
        &["check", "--help"],
        &["info", "--help"],
        &["bench", "--help"],
        &["tradeoff", "--help"],
    ] {
        let out = raytracer(&root(), args);
        assert!(out.status.success() && !out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn exr_table_sets_compression_and_float() {
    let dir = scratch();
    let jobs = write_job(
        dir.path(),
        "[[job]]\nname = \"c\"\nexr = { path = \"{name}.exr\", compression = \"piz\", float = true }\n",
    );
    raytracer_ok(dir.path(), &["render", &jobs]);
    let image = load(&dir.path().join("c.exr"));
    let compression = image.attributes.iter().find(|(k, _)| k == "compression").map(|(_, v)| v.to_lowercase());
    assert!(compression.as_deref().is_some_and(|c| c.contains("piz")), "{compression:?}");
    assert!(image.channels.iter().all(|c| c.sample_type.to_string() == "float"));
}

#[test]
fn an_ldr_name_without_tga_or_png_is_refused_before_rendering() {
    let dir = scratch();
    let jobs = write_job(dir.path(), "[[job]]\nname = \"j\"\nldr = [\"{name}.jpg\"]\n");
    let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["render", &jobs]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("j.jpg must end in .tga or .png"), "{stderr}");
    let scene = repo("scenes/course/scene4_01_sphere_shadow.txt");
    let out = raytracer(dir.path(), &["-input", scene.to_str().unwrap(), "-size", "4", "4", "-output", "o.jpg"]);
    let (stderr, code) = stderr_and_code(&out);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("o.jpg: an output image must end in .tga or .png"), "{stderr}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "nothing but the job file");
}
