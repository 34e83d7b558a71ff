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
    assert!(stderr.contains("jobs.toml:8:15: samples 0 is outside 1..=4096"), "{stderr}");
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

/// The rendering intent of the PNG at `path`'s `sRGB` chunk, if it has one.
fn srgb_chunk(path: &Path) -> Option<u8> {
    imgtool::png_srgb_intent(&std::fs::read(path).unwrap())
}

#[test]
fn pngs_written_with_the_srgb_transfer_carry_the_srgb_chunk() {
    // The beauty through the sRGB curve says so; the course's bytes (no curve) and
    // previews do not claim a colour space they were not made in.
    let dir = scratch();
    let jobs = write_job(
        dir.path(),
        "[[job]]\nname = \"course\"\nldr = [\"{name}.png\"]\npasses_ldr = [\"N\"]\n\n\
         [[job]]\nname = \"filmic\"\nldr = [\"{name}.png\"]\ntonemap = { preset = \"filmic\" }\n\n\
         [[job]]\nname = \"srgb\"\nldr = [\"{name}.png\"]\ntonemap = { operator = \"clamp\", transfer = \"srgb\" }\n",
    );
    raytracer_ok(dir.path(), &["render", &jobs]);
    let chunk = |name: &str| srgb_chunk(&dir.path().join(name));
    assert_eq!(chunk("filmic.png"), Some(0), "perceptual intent");
    assert_eq!(chunk("srgb.png"), Some(0));
    assert_eq!(chunk("course.png"), None);
    assert_eq!(chunk("course.N.png"), None);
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
    // 16 of the gem's facets have a neighbour's corner in front of them (`world::clear`).
    let clear = "clear-sided triangles: 94";
    for needle in
        ["perspective, angle 15°", "110 triangles", "lights: 3", "materials: 2", "bounds", "BVH", closed, clear]
    {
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

/// `exr.zip_level` trades time for size only: every level's file holds the same
/// pixels, the default's bytes are level 2's, and a higher level is smaller.
#[test]
fn exr_zip_level_changes_the_size_but_not_the_pixels() {
    let dir = scratch();
    // The same job (its name is in the header) into a folder per level.
    let file = |label: &str| dir.path().join(label).join("g.exr");
    for (label, level) in
        [("default", ""), ("l1", ", zip_level = 1"), ("l2", ", zip_level = 2"), ("l9", ", zip_level = 9")]
    {
        let body = format!("[[job]]\nname = \"g\"\npasses = \"all\"\nexr = {{ path = \"{{name}}.exr\"{level} }}\n");
        let jobs = write_job(dir.path(), &body);
        raytracer_ok(dir.path(), &["render", &jobs, "--out-dir", label]);
    }
    let bytes = |label: &str| std::fs::read(file(label)).unwrap();
    assert!(bytes("default") == bytes("l2"), "the default is not level 2's bytes");
    let (l1, l2, l9) = (bytes("l1").len(), bytes("l2").len(), bytes("l9").len());
    println!("40 x 30, every pass: level 1 {l1} bytes, 2 {l2}, 9 {l9}");
    assert!(l9 < l2 && l2 < l1, "sizes at levels 1 / 2 / 9: {l1} / {l2} / {l9}");
    let default = load(&file("default"));
    for label in ["l1", "l9"] {
        let image = load(&file(label));
        assert_eq!(image.channels.len(), default.channels.len(), "{label}");
        for (a, b) in image.channels.iter().zip(&default.channels) {
            assert_eq!(a.name, b.name, "{label}");
            let same = a.data.iter().zip(&b.data).all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same, "{label}: {} differs from the default's", a.name);
        }
    }
}

#[test]
fn an_ldr_name_without_tga_or_png_is_refused_before_rendering() {
    let dir = scratch();
    let jobs = write_job(dir.path(), "[[job]]\nname = \"j\"\nldr = [\"{name}.jpg\"]\n");
    let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["render", &jobs]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("error: jobs.toml:7:7: job 'j': ldr output j.jpg must end in .tga or .png"), "{stderr}");
    let scene = repo("scenes/course/scene4_01_sphere_shadow.txt");
    let out = raytracer(dir.path(), &["-input", scene.to_str().unwrap(), "-size", "4", "4", "-output", "o.jpg"]);
    let (stderr, code) = stderr_and_code(&out);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("error: -output: output o.jpg must end in .tga or .png"), "{stderr}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "nothing but the job file");
}

/// The job names `check` lists, in order.
fn checked_names(args: &[&str]) -> Vec<String> {
    let out = raytracer(&root(), args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{args:?}: {}\n{stdout}", String::from_utf8_lossy(&out.stderr));
    stdout.lines().filter(|l| l.contains(" -> ")).map(|l| l.split(':').next().unwrap_or_default().to_string()).collect()
}

#[test]
fn set_over_a_swept_key_replaces_the_sweep_and_its_suffixes() {
    let all = checked_names(&["check", "configs/assignment4.toml"]);
    assert_eq!(all.len(), 27);
    let names = checked_names(&["check", "configs/assignment4.toml", "--set", "bounces=2"]);
    // 4_04a–d, 4_06a–f and 4_14a–f swept bounces: each becomes one job.
    assert_eq!(names.len(), 27 - 3 - 5 - 5, "{names:?}");
    for name in ["output4_04", "output4_06", "output4_14", "output4_01", "output4_13"] {
        assert!(names.contains(&name.to_string()), "{name} missing from {names:?}");
    }
    // Without names for new values, a sweep is refused at the name that cannot tell
    // its jobs apart (4_01's, the first entry).
    let out = raytracer(&root(), &["check", "configs/assignment4.toml", "--set", "bounces=[1, 3]"]);
    let (stderr, code) = stderr_and_code(&out);
    assert_eq!(code, 2, "{stderr}");
    let expected = "error: configs/assignment4.toml:17:8: a sweep's jobs need names of their own";
    assert!(stderr.lines().any(|l| l.starts_with(expected)), "{stderr}");
    // A list replaces a sweep too, and new suffixes name its jobs.
    let dir = scratch();
    let scene = repo("scenes/course/scene4_04_reflective_sphere.txt");
    let text = format!(
        "[defaults]\nsize = [8, 8]\nscene = {:?}\nldr = [\"{{name}}.tga\"]\n\n\
         [[job]]\nname = \"g{{suffix}}\"\nbounces = [0, 1, 2]\nsuffix = [\"a\", \"b\", \"c\"]\n\n\
         [[job]]\nname = \"h_b{{bounces}}\"\nbounces = 1\n",
        scene.to_str().unwrap()
    );
    std::fs::write(dir.path().join("jobs.toml"), text).unwrap();
    let file = dir.path().join("jobs.toml");
    let check = |sets: &[&str]| {
        let mut args = vec!["check", file.to_str().unwrap()];
        sets.iter().for_each(|s| args.extend(["--set", s]));
        checked_names(&args)
    };
    assert_eq!(check(&[]), ["ga", "gb", "gc", "h_b1"]);
    assert_eq!(check(&["bounces=4"]), ["g", "h_b4"]);
    assert_eq!(check(&["bounces=[4, 5]", "suffix=[\"x\", \"y\"]"]), ["gx", "gy", "h_b4", "h_b5"]);
}

#[test]
fn set_over_an_unswept_key_keeps_every_sweep() {
    let out = raytracer(&root(), &["check", "configs/assignment4.toml", "--set", "weight=0.1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    let jobs: Vec<&str> = stdout.lines().filter(|l| l.contains(" -> ")).collect();
    assert_eq!(jobs.len(), 27);
    assert!(jobs.iter().all(|l| l.contains("weight 0.1 ")), "{stdout}");
    for (name, bounces) in [("output4_14a", 0), ("output4_14f", 5), ("output4_06c", 2)] {
        let line = jobs.iter().find(|l| l.starts_with(&format!("{name}:"))).unwrap();
        assert!(line.contains(&format!("bounces {bounces} ")), "{line}");
    }
}

#[test]
fn a_set_override_renders_what_the_course_flag_renders() {
    // `--set bounces=2` on the gem's sweep and `-bounces 2` on the course line take the
    // same road: the same bytes.
    let dir = scratch();
    let out = dir.path().join("jobs");
    let args =
        ["render", "configs/assignment4.toml", "--job", "output4_14", "--set", "bounces=2", "--set", "passes=[]"];
    raytracer_ok(&root(), &[&args[..], &["--out-dir", out.to_str().unwrap()]].concat());
    let scene = repo("scenes/course/scene4_14_faceted_gem.txt");
    let course = dir.path().join("course.tga");
    let line = format!(
        "-input {} -size 200 200 -output {} -shadows -shade_back -bounces 2 -weight 0.01",
        scene.display(),
        course.display()
    );
    raytracer_ok(&root(), &line.split(' ').collect::<Vec<_>>());
    assert!(std::fs::read(out.join("output4_14.tga")).unwrap() == std::fs::read(&course).unwrap());
}

#[test]
fn every_road_refuses_a_bad_value_with_the_same_words_at_its_own_place() {
    let dir = scratch();
    let scene = repo("scenes/course/scene4_01_sphere_shadow.txt");
    let body =
        format!("[[job]]\nname = \"a\"\nscene = {:?}\nsize = [8, 8]\nldr = [\"a.tga\"]\n", scene.to_str().unwrap());
    std::fs::write(dir.path().join("ok.toml"), &body).unwrap();
    std::fs::write(dir.path().join("bad.toml"), body.replace("size = [8, 8]", "size = [8, 8]\nbounces = 65")).unwrap();
    let rule = "bounces 65 is outside 0..=64";
    let roads: [(&[&str], String); 4] = [
        (&["check", "bad.toml"], format!("error: bad.toml:5:11: {rule}")),
        (&["check", "ok.toml", "--set", "bounces=65"], format!("error: --set bounces=65: {rule}")),
        (
            &["tradeoff", "ok.toml", "--vary", "bounces=1,65", "--out-dir", "t"],
            format!("error: --vary bounces=1,65: {rule}"),
        ),
        (
            &["-input", scene.to_str().unwrap(), "-size", "8", "8", "-output", "o.tga", "-bounces", "65"],
            format!("error: -bounces: {rule}"),
        ),
    ];
    for (args, expected) in roads {
        let (stderr, code) = stderr_and_code(&raytracer(dir.path(), args));
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.lines().any(|l| l == expected), "{args:?}: expected\n  {expected}\nin\n{stderr}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "nothing written but the two job files");
}

#[test]
fn set_values_parse_strictly() {
    let dir = scratch();
    let jobs = write_job(dir.path(), "[[job]]\nname = \"a\"\nldr = [\"{name}.tga\"]\n");
    for (set, expected) in [
        ("weight=-1", "error: --set weight=-1: weight -1 must be a finite, non-negative number"),
        ("weight=abc", "error: --set weight=abc: weight: 'abc' is not a TOML value"),
        (
            "exr={path=\"{name}.exr\",float=maybe}",
            "error: --set exr={path=\"{name}.exr\",float=maybe}: exr: '{path=\"{name}.exr\",float=maybe}' is not a TOML value",
        ),
        (
            "size=[8, 9, 1000000]",
            "error: --set size=[8, 9, 1000000]: size: expected an array of two whole numbers [width, height], found 3 elements",
        ),
        (
            "specular=blin",
            "error: --set specular=blin: specular: 'blin' is not one of phong, blinn (did you mean 'blinn'?)",
        ),
        ("bouncez=2", "error: --set bouncez=2: unknown key 'bouncez' (did you mean 'bounces'?); the keys are"),
        ("bounces", "error: --set bounces: expected KEY=VALUE"),
        (
            "transparent_background=3",
            "error: --set transparent_background=3: transparent_background: expected true or false, found 3",
        ),
        // A name ending in `/` makes `{name}.tga` a file named `.tga`, with no extension.
        ("name=\"d/\"", "error: jobs.toml:7:7: job 'd/': ldr output d/.tga must end in .tga or .png"),
    ] {
        let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["render", &jobs, "--set", set]));
        assert_eq!(code, 2, "{set}: {stderr}");
        assert!(stderr.lines().any(|l| l.starts_with(expected)), "{set}: expected\n  {expected}\nin\n{stderr}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "nothing but the job file");
    // A bare word stands for a string only where the key takes names.
    raytracer_ok(dir.path(), &["render", &jobs, "--set", "specular=blinn", "--set", "ldr=[\"b.tga\"]"]);
    assert!(dir.path().join("b.tga").exists());
}
