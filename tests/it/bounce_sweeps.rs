//! Bounce sweeps in a batch take one trace (`raytracer::job::shared`): the files are the
//! bytes of jobs traced one by one (`--trace-each`), ray counts included; only
//! consecutive jobs that differ in nothing but bounces share, within the limits; and a
//! job of a group that fails takes no other job with it.

use crate::bad_input::listing;
use crate::harness::*;
use raytracer::job::load::{LoadOptions, load_str};
use raytracer::job::shared::{shared_group, shared_groups};
use std::path::Path;

fn json_lines(stdout: &[u8]) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(stdout).lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect()
}

/// A gem bounce sweep writing every pass to an EXR, the beauty to a TGA and the
/// reflection pass to a PNG preview, into `folders[i]` for job `i` (`.` when none).
fn sweep_file(dir: &Path, bounces: &[u32], folders: &[&str]) -> String {
    sweep_file_with(dir, bounces, folders, "")
}

/// [`sweep_file`] with `extra` lines in its defaults.
fn sweep_file_with(dir: &Path, bounces: &[u32], folders: &[&str], extra: &str) -> String {
    let scene = repo("scenes/course/scene4_14_faceted_gem.txt");
    let mut text = format!(
        "[defaults]\nscene = {:?}\nsize = [40, 30]\nshadows = true\nshade_back = true\nweight = 0.01\npasses = \"all\"\n{extra}\n",
        scene.to_str().unwrap()
    );
    for (i, b) in bounces.iter().enumerate() {
        let folder = folders.get(i).copied().unwrap_or(".");
        text += &format!(
            "[[job]]\nname = \"b{b}\"\nbounces = {b}\nexr = \"{folder}/{{name}}.exr\"\nldr = [\"{folder}/{{name}}.tga\"]\n\
             passes_ldr = [{{ pass = \"reflection\", path = \"{folder}/{{name}}-reflection.png\" }}]\n"
        );
    }
    std::fs::write(dir.join("sweep.toml"), text).unwrap();
    "sweep.toml".into()
}

fn render(dir: &Path, jobs: &str, out: &str, extra: &[&str]) -> std::process::Output {
    let out = dir.join(out);
    raytracer(dir, &[&["render", jobs, "--json", "--out-dir", out.to_str().unwrap()], extra].concat())
}

#[test]
fn a_bounce_sweep_takes_one_trace_and_writes_the_bytes_of_separate_traces() {
    sweep_against_trace_each("");
}

#[test]
fn an_antialiased_bounce_sweep_takes_one_trace_and_writes_the_bytes_of_separate_traces() {
    sweep_against_trace_each("sampler = \"jittered\"\nsamples = 4\nfilter = { kind = \"tent\", radius = 1.5 }");
}

#[test]
fn a_bounce_sweep_over_a_transparent_background_takes_one_trace_and_writes_the_same_bytes() {
    // Misses are RGBA 0 and the beauty premultiplied, with the composite kept apart.
    sweep_against_trace_each("transparent_background = true");
}

/// The sweep of 0, 1, 2, 3 and 5 bounces with `extra` defaults, rendered sharing a
/// trace and with `--trace-each`: the same files and ray counts.
fn sweep_against_trace_each(extra: &str) {
    let dir = scratch();
    let jobs = sweep_file_with(dir.path(), &[0, 1, 2, 3, 5], &[], extra);
    let shared = render(dir.path(), &jobs, "shared", &[]);
    let each = render(dir.path(), &jobs, "each", &["--trace-each"]);
    for out in [&shared, &each] {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let (files, each_files) = (listing(&dir.path().join("shared")), listing(&dir.path().join("each")));
    assert_eq!(files.len(), 15);
    assert_eq!(files, each_files);
    for name in &files {
        let read = |run: &str| std::fs::read(dir.path().join(run).join(name)).unwrap();
        assert!(read("shared") == read("each"), "{name} differs from the job traced on its own");
    }
    let rays = |out: &std::process::Output| -> Vec<u64> {
        json_lines(&out.stdout).iter().map(|l| l["rays"].as_u64().unwrap()).collect()
    };
    assert_eq!(rays(&shared), rays(&each), "each job reports the rays of its own trace");
    assert!(rays(&shared).windows(2).all(|w| w[0] < w[1]), "deeper bounces trace more rays: {:?}", rays(&shared));
    let told = String::from_utf8_lossy(&shared.stderr);
    assert!(told.contains("one trace for it and the 4 jobs after it (bounces 0 to 5)"), "{told}");
    for later in ["b1", "b2", "b3", "b5"] {
        assert!(told.contains(&format!("{later}: 40x30 [")) && told.contains("from b0's trace"), "{told}");
    }
    let alone = String::from_utf8_lossy(&each.stderr);
    assert!(!alone.contains("trace"), "--trace-each: every job on its own\n{alone}");
    println!("{extra:?}: {} files identical; rays per job {:?}", files.len(), rays(&shared));
}

#[test]
fn only_consecutive_jobs_that_differ_in_bounces_alone_share_within_the_limits() {
    let scene = |name: &str| format!("{:?}", repo(&format!("scenes/course/{name}")).to_str().unwrap());
    let (gem, sphere) = (scene("scene4_14_faceted_gem.txt"), scene("scene4_04_reflective_sphere.txt"));
    let job = |name: &str, extra: &str| format!("[[job]]\nname = \"{name}\"\nldr = [\"{name}.tga\"]\n{extra}\n");
    let mut text = format!("[defaults]\nscene = {gem}\nsize = [20, 20]\nshadows = true\n");
    text += &job("a0", "bounces = 0");
    text += &job("a1", "bounces = 3");
    text += &job("other_scene", &format!("bounces = 1\nscene = {sphere}"));
    text += &job("other_size", "bounces = 2\nsize = [20, 21]");
    text += &job("other_weight", "bounces = 2\nweight = 0.5");
    text += &job("aa1", "bounces = 1\nsamples = 4\nsampler = \"jittered\"");
    text += &job("aa2", "bounces = 2\nsamples = 4\nsampler = \"jittered\"");
    text += &job("adaptive1", "bounces = 1\nadaptive = { min = 4, max = 16, threshold = 0.01 }");
    text += &job("adaptive2", "bounces = 2\nadaptive = { min = 4, max = 16, threshold = 0.01 }");
    text += &job("passes", "bounces = 2\npasses = [\"N\"]\nexr = \"passes.exr\"");
    text += "[[job]]\nname = \"s{bounces}\"\nldr = [\"{name}.tga\"]\nbounces = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n";
    text += &job("big0", "bounces = 0\nsize = [4096, 4096]\npasses = \"all\"\nexr = \"big0.exr\"");
    text += &job("big1", "bounces = 1\nsize = [4096, 4096]\npasses = \"all\"\nexr = \"big1.exr\"");
    let dir = scratch();
    let file = load_str(&dir.path().join("jobs.toml"), &text, &LoadOptions::default()).unwrap();
    let jobs: Vec<_> = file.jobs.iter().collect();
    let names: Vec<&str> = jobs.iter().map(|j| j.name.as_str()).collect();
    let groups = shared_groups(&jobs);
    // a0 a1 | other_scene | other_size | other_weight | aa1 aa2 | adaptive1 | adaptive2 | passes
    // | s0…s7 | s8 s9 | big0 | big1
    assert_eq!(groups, [2, 1, 1, 1, 2, 1, 1, 1, 8, 2, 1, 1], "{names:?}");
    assert_eq!(shared_group(&[]), 0);
    // `passes` has the settings of `other_weight`'s neighbours but another film; the
    // 4096² all-pass films (over 256 MiB for two) are each traced alone.
}

/// The sweep of `bounces` with outputs into `folders` (`missing` does not exist): each
/// job's status, and its files against the same jobs traced on their own.
fn failing_sweep(bounces: &[u32], folders: &[&str], expected: &[&str]) {
    let dir = scratch();
    let out = render(dir.path(), &sweep_file(dir.path(), bounces, folders), "run", &[]);
    let (stderr, code) = stderr_and_code(&out);
    assert_ne!(code, 0, "{stderr}");
    let status: Vec<String> = json_lines(&out.stdout).iter().map(|l| l["status"].as_str().unwrap().into()).collect();
    assert_eq!(status, expected, "{stderr}");
    let done: Vec<u32> = bounces.iter().zip(expected).filter(|(_, s)| **s == "done").map(|(b, _)| *b).collect();
    let each = render(dir.path(), &sweep_file(dir.path(), &done, &[]), "each", &["--trace-each"]);
    assert!(each.status.success(), "{}", String::from_utf8_lossy(&each.stderr));
    for b in done {
        for name in [format!("b{b}.exr"), format!("b{b}.tga"), format!("b{b}-reflection.png")] {
            let read = |run: &str| std::fs::read(dir.path().join(run).join(&name)).unwrap();
            assert!(read("run") == read("each"), "{name} differs from the job traced on its own");
        }
    }
    println!("{bounces:?} into {folders:?}: {status:?}\n{stderr}");
}

#[test]
fn a_failing_job_of_a_sweep_takes_no_other_job_with_it() {
    // Later jobs fail (their folders are missing): the first traced for all, and the
    // rest still take their films from that trace.
    failing_sweep(&[0, 1, 2, 3], &[".", "missing", ".", "missing"], &["done", "failed", "done", "failed"]);
    // The first fails before tracing: the next traces for those after it.
    failing_sweep(&[0, 1, 2, 3], &["missing", ".", ".", "."], &["failed", "done", "done", "done"]);
}

#[test]
fn a_bounce_sweep_under_skip_existing_shares_its_trace_and_skips_what_is_finished() {
    let dir = scratch();
    let jobs = sweep_file(dir.path(), &[0, 1, 2, 3], &[]);
    let each = render(dir.path(), &jobs, "each", &["--trace-each"]);
    assert!(each.status.success(), "{}", String::from_utf8_lossy(&each.stderr));
    let run = |expected: [&str; 4], told: &[&str]| {
        let out = render(dir.path(), &jobs, "run", &["--skip-existing"]);
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{stderr}");
        let status: Vec<String> =
            json_lines(&out.stdout).iter().map(|l| l["status"].as_str().unwrap().into()).collect();
        assert_eq!(status, expected, "{stderr}");
        for line in told {
            assert!(stderr.contains(line), "no '{line}' in\n{stderr}");
        }
        println!("{status:?}\n{stderr}");
    };
    let remove = |names: &[&str]| {
        for name in names {
            for file in [format!("{name}.exr"), format!("{name}.tga"), format!("{name}-reflection.png")] {
                std::fs::remove_file(dir.path().join("run").join(file)).unwrap();
            }
        }
    };
    // All four from one trace, each recorded; then all four found finished.
    run(["done"; 4], &["one trace for it and the 3 jobs after it", "b3: 40x30 [", "from b0's trace"]);
    run(["skipped"; 4], &[]);
    // The first and the third again: the first traces for the third, the others stay.
    remove(&["b0", "b2"]);
    run(["done", "skipped", "done", "skipped"], &["one trace for it and the job after it (bounces 0 to 2)"]);
    // The second alone: the first is finished, so the second traces, for itself only.
    remove(&["b1"]);
    run(["skipped", "done", "skipped", "skipped"], &["b1: 40x30 ["]);
    for name in listing(&dir.path().join("each")) {
        let read = |run: &str| std::fs::read(dir.path().join(run).join(&name)).unwrap();
        assert!(read("run") == read("each"), "{name} differs from the job traced on its own");
    }
}

/// A sweep longer than the batch keeps pending (its jobs complete their files side by
/// side while later ones start from the trace): every message still comes in job
/// order, a job's prologue note (a stale temporary removed from a folder it is the
/// first to write into) just before its summary, a job failing in the middle (its
/// folder, new to the batch, is missing) is reported as itself, and each file is the
/// bytes of its job traced on its own.
#[test]
fn a_long_sweep_completes_its_files_side_by_side_and_reports_in_job_order() {
    let dir = scratch();
    let late = dir.path().join("run/late");
    std::fs::create_dir_all(&late).unwrap();
    // Named like a temporary of a process that cannot exist, untouched for two minutes.
    let stale = late.join(".old.tga.999999999.0.tmp");
    std::fs::write(&stale, b"left by a killed render").unwrap();
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(120);
    std::fs::File::options().write(true).open(&stale).unwrap().set_modified(old).unwrap();
    let bounces = [0, 1, 2, 3, 4, 5, 6];
    let folders = [".", ".", ".", ".", "late", "missing", "."];
    let out = render(dir.path(), &sweep_file(dir.path(), &bounces, &folders), "run", &[]);
    let (stderr, code) = stderr_and_code(&out);
    assert_eq!(code, 1, "{stderr}");
    let status: Vec<String> = json_lines(&out.stdout).iter().map(|l| l["status"].as_str().unwrap().into()).collect();
    assert_eq!(status, ["done", "done", "done", "done", "done", "failed", "done"], "{stderr}");
    let starts = ["b0: ", "b1: ", "b2: ", "b3: ", "note: removed ", "b4: ", "error: job 'b5'", "b6: "];
    let told: Vec<&str> = stderr.lines().filter_map(|l| starts.into_iter().find(|p| l.starts_with(p))).collect();
    assert_eq!(told, starts, "{stderr}");
    assert!(stderr.contains("one trace for it and the 6 jobs after it (bounces 0 to 6)"), "{stderr}");
    assert!(!stale.exists(), "the stale temporary is still there");
    // Folders are cleaned and probed once a batch, each when a job first writes there:
    // the folder of b5, new at b5, fails it before its files are opened.
    assert!(stderr.contains("/missing: No such file or directory"), "{stderr}");
    assert!(stderr.contains("error: job 'b5': ") && stderr.contains("cannot write into "), "{stderr}");
    let done = [0, 1, 2, 3, 4, 6];
    let each = render(dir.path(), &sweep_file(dir.path(), &done, &[]), "each", &["--trace-each"]);
    assert!(each.status.success(), "{}", String::from_utf8_lossy(&each.stderr));
    for (b, folder) in bounces.iter().zip(folders).filter(|(b, _)| done.contains(*b)) {
        for name in [format!("b{b}.exr"), format!("b{b}.tga"), format!("b{b}-reflection.png")] {
            let read = |path: std::path::PathBuf| std::fs::read(path).unwrap();
            let (got, want) = (dir.path().join("run").join(folder).join(&name), dir.path().join("each").join(&name));
            assert!(read(got) == read(want), "{name} differs from the job traced on its own");
        }
    }
    println!("{status:?}\n{stderr}");
}
