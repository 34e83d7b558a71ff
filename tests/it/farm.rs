//! The farm contract through the binary (issue 14): shards and item ranges split the
//! jobs with the bytes of one machine, tiles merge into the bytes of a whole render for
//! every sampler and filter, merges refuse what does not fit, `--skip-existing` skips
//! only what is finished, SIGTERM leaves no temporary, and the machine-readable output
//! (plan, summary lines, progress lines) has the shape submitters parse.

use crate::harness::*;
use std::path::Path;
use std::process::{Command, Stdio};

fn json_lines(stdout: &[u8]) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(stdout).lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect()
}

/// A job file of one gem job with these extra lines (sampler, filter, size).
fn gem_job(dir: &Path, extra: &str) {
    let scene = repo("scenes/course/scene4_14_faceted_gem.txt");
    let text = format!(
        "[[job]]\nname = \"gem\"\nscene = {:?}\nshadows = true\nshade_back = true\nbounces = 4\nweight = 0.01\n\
         passes = \"all\"\nexr = \"{{name}}.exr\"\nldr = [\"{{name}}.tga\", \"{{name}}.png\"]\n{extra}\n",
        scene.to_str().unwrap()
    );
    std::fs::write(dir.join("gem.toml"), text).unwrap();
}

fn same_files(a: &Path, b: &Path, names: &[&str]) {
    for name in names {
        let (x, y) = (std::fs::read(a.join(name)).unwrap(), std::fs::read(b.join(name)).unwrap());
        assert!(x == y, "{name} differs between {} and {}", a.display(), b.display());
    }
}

#[test]
fn shards_and_item_ranges_give_the_bytes_of_one_machine() {
    let dir = scratch();
    let jobs = repo("configs/assignment4.toml");
    let jobs = jobs.to_str().unwrap();
    let one = dir.path().join("one");
    raytracer_ok(dir.path(), &["render", jobs, "--quiet", "--out-dir", one.to_str().unwrap()]);
    let shards = dir.path().join("shards");
    let mut seen = Vec::new();
    for i in 0..4 {
        let out = raytracer(
            dir.path(),
            &["render", jobs, "--shard", &format!("{i}/4"), "--json", "--quiet", "--out-dir", shards.to_str().unwrap()],
        );
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        for line in json_lines(&out.stdout) {
            let index = line["index"].as_u64().unwrap();
            assert_eq!(index % 4, i, "shard {i} rendered job {index}");
            assert_eq!((line["status"].as_str(), line["exit_code"].as_u64()), (Some("done"), Some(0)));
            assert!(line["rays"].as_u64().unwrap() > 0 && line["seconds"].as_f64().unwrap() > 0.0);
            seen.push(index);
        }
    }
    seen.sort_unstable();
    assert_eq!(seen, (0..27).collect::<Vec<u64>>(), "every job exactly once");
    let names: Vec<String> = listing(&one);
    assert_eq!(names.len(), 54);
    assert_eq!(names, listing(&shards));
    same_files(&one, &shards, &names.iter().map(String::as_str).collect::<Vec<_>>());
    let items = dir.path().join("items");
    let out = raytracer(
        dir.path(),
        &["render", jobs, "--items", "9-11", "--json", "--quiet", "--out-dir", items.to_str().unwrap()],
    );
    let indices: Vec<u64> = json_lines(&out.stdout).iter().map(|l| l["index"].as_u64().unwrap()).collect();
    assert_eq!(indices, vec![9, 10, 11]);
    let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["render", jobs, "--items", "30-31"]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--items 30-31: the job file has 27 jobs (indices 0-26)"), "{stderr}");
    assert_eq!(stderr_and_code(&raytracer(dir.path(), &["render", jobs, "--shard", "4/4"])).1, 2);
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// A batch overlaps each job's file completion with the next job's render (issue 15):
/// summaries, messages and errors still come in job order, a job failing between two
/// others is reported as itself, every file is the bytes of its job rendered alone,
/// and `--fail-fast` renders nothing after the failure.
#[test]
fn overlapped_jobs_report_in_order_and_write_the_bytes_of_each_job_alone() {
    let dir = scratch();
    let scene = repo("scenes/course/scene4_14_faceted_gem.txt");
    let text = format!(
        "[defaults]\nscene = {:?}\nsize = [96, 80]\nshadows = true\nbounces = 2\npasses = \"all\"\n\
         exr = \"{{name}}.exr\"\nldr = [\"{{name}}.tga\", \"{{name}}.png\"]\n\
         [[job]]\nname = \"a\"\n[[job]]\nname = \"b\"\nldr = [\"no/such/folder/{{name}}.tga\"]\n\
         [[job]]\nname = \"c\"\nsamples = 4\nsampler = \"jittered\"\n[[job]]\nname = \"d\"\n",
        scene.to_str().unwrap()
    );
    std::fs::write(dir.path().join("jobs.toml"), text).unwrap();
    let out = raytracer(dir.path(), &["render", "jobs.toml", "--json", "--out-dir", "all"]);
    assert_eq!(out.status.code(), Some(1));
    let lines = json_lines(&out.stdout);
    let order: Vec<(&str, &str)> =
        lines.iter().map(|l| (l["name"].as_str().unwrap(), l["status"].as_str().unwrap())).collect();
    println!("summaries: {order:?}");
    assert_eq!(order, [("a", "done"), ("b", "failed"), ("c", "done"), ("d", "done")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let starts: Vec<&str> = stderr
        .lines()
        .filter_map(|l| ["a: ", "error: job 'b'", "c: ", "d: "].into_iter().find(|p| l.starts_with(p)))
        .collect();
    assert_eq!(starts, ["a: ", "error: job 'b'", "c: ", "d: "], "{stderr}");
    for name in ["a", "c", "d"] {
        let alone = format!("alone-{name}");
        raytracer_ok(dir.path(), &["render", "jobs.toml", "--job", name, "--out-dir", &alone]);
        let files = ["exr", "tga", "png"].map(|e| format!("{name}.{e}"));
        same_files(&dir.path().join("all"), &dir.path().join(&alone), &files.each_ref().map(String::as_str));
    }
    let out = raytracer(dir.path(), &["render", "jobs.toml", "--json", "--fail-fast", "--out-dir", "fast"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(json_lines(&out.stdout).len(), 2, "--fail-fast stops after b");
    assert_eq!(listing(&dir.path().join("fast")), ["a.exr", "a.png", "a.tga"]);
}

#[test]
fn plan_lists_every_job_in_order_with_outputs_and_costs_that_add_up() {
    let dir = scratch();
    let out = raytracer(dir.path(), &["plan", repo("configs/assignment4.toml").to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let plan = json_lines(&out.stdout);
    assert_eq!(plan.len(), 27);
    let total: f64 = plan.iter().map(|e| e["relative_cost"].as_f64().unwrap()).sum();
    assert!((total - 1.0).abs() < 1e-9, "relative costs add up to {total}");
    for (i, e) in plan.iter().enumerate() {
        assert_eq!(e["index"].as_u64(), Some(i as u64));
        assert_eq!(e["size"], serde_json::json!([200, 200]));
        assert_eq!(e["outputs"].as_array().unwrap().len(), 2, "{e}");
        assert!(e["estimated_rays"].as_u64().unwrap() >= 40_000, "{e}");
    }
    assert_eq!(plan[0]["name"], "output4_01");
    // The bounce sweeps 4_04a–d, 4_06a–f and 4_14a–f take their first job's trace.
    let traced_by: Vec<Option<u64>> = plan.iter().map(|e| e["traced_by"].as_u64()).collect();
    let mut expected = vec![None; 27];
    for (head, later) in [(3, 4..7), (8, 9..14), (21, 22..27)] {
        later.for_each(|i| expected[i] = Some(head));
    }
    assert_eq!(traced_by, expected);
    // The estimate is within 10 % of the rays the render counts, job by job.
    let render = raytracer(
        dir.path(),
        &[
            "render",
            repo("configs/assignment4.toml").to_str().unwrap(),
            "--items",
            "20-26",
            "--json",
            "--quiet",
            "--out-dir",
            "o",
        ],
    );
    for line in json_lines(&render.stdout) {
        let estimate = plan[line["index"].as_u64().unwrap() as usize]["estimated_rays"].as_f64().unwrap();
        let rays = line["rays"].as_f64().unwrap();
        println!("{}: estimated {estimate}, traced {rays}", line["name"]);
        assert!((estimate / rays - 1.0).abs() < 0.10, "{}: estimated {estimate}, traced {rays}", line["name"]);
    }
}

#[test]
fn tiles_merge_into_the_bytes_of_a_whole_render_for_every_sampler_and_filter() {
    let cases = [
        ("", 2),
        ("samples = 4\nsampler = \"uniform\"\n[job.filter]\nkind = \"box\"\nradius = 1.5", 3),
        ("samples = 3\nsampler = \"random\"\n[job.filter]\nkind = \"gaussian\"\nsigma = 0.6", 4),
        ("samples = 4\nsampler = \"jittered\"\n[job.filter]\nkind = \"tent\"\nradius = 1.0", 8),
        ("samples = 4\nsampler = \"jittered\"\n[job.filter]\nkind = \"box\"\nradius = 0.5", 5),
        ("samples = 2\nsampler = \"random\"\n[job.filter]\nkind = \"tent\"\nradius = 2.5", 3),
        ("samples = 4\nsampler = \"uniform\"\n[job.filter]\nkind = \"gaussian\"\nsigma = 1.5", 2),
        // Tiles carry a transparent film's composite, so the TGA and PNG merge too.
        (
            "transparent_background = true\nsamples = 4\nsampler = \"jittered\"\n[job.filter]\nkind = \"tent\"\nradius = 1.5",
            3,
        ),
    ];
    for (extra, tiles) in cases {
        let dir = scratch();
        gem_job(dir.path(), &format!("size = [61, 47]\n{extra}"));
        raytracer_ok(dir.path(), &["render", "gem.toml", "--quiet", "--out-dir", "whole"]);
        for i in 0..tiles {
            raytracer_ok(
                dir.path(),
                &["render", "gem.toml", "--quiet", "--out-dir", "tiled", "--tile", &format!("{i}/{tiles}")],
            );
        }
        raytracer_ok(dir.path(), &["merge", "gem.toml", "--quiet", "--out-dir", "tiled", "--remove-tiles"]);
        same_files(&dir.path().join("whole"), &dir.path().join("tiled"), &["gem.exr", "gem.tga", "gem.png"]);
        assert_eq!(listing(&dir.path().join("tiled")), vec!["gem.exr", "gem.png", "gem.tga"], "{extra}");
    }
}

#[test]
fn merge_refuses_missing_tiles_other_settings_and_mixed_tilings() {
    let dir = scratch();
    gem_job(dir.path(), "size = [40, 40]\nsamples = 4\nsampler = \"jittered\"");
    for i in [0, 2] {
        raytracer_ok(dir.path(), &["render", "gem.toml", "--quiet", "--out-dir", "t", "--tile", &format!("{i}/3")]);
    }
    let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["merge", "gem.toml", "--out-dir", "t"]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("job 'gem': 1 of 3 tiles missing: t/gem.tile-1-of-3.exr"), "{stderr}");
    raytracer_ok(
        dir.path(),
        &["render", "gem.toml", "--quiet", "--out-dir", "t", "--tile", "1/3", "--set", "bounces=2"],
    );
    let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["merge", "gem.toml", "--out-dir", "t"]));
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("t/gem.tile-1-of-3.exr: tile 1/3 does not belong to job 'gem' as it is now: the settings"),
        "{stderr}"
    );
    assert!(!dir.path().join("t/gem.exr").exists(), "nothing written by a refused merge");
    raytracer_ok(dir.path(), &["render", "gem.toml", "--quiet", "--out-dir", "t", "--tile", "0/2"]);
    let (stderr, _) = stderr_and_code(&raytracer(dir.path(), &["merge", "gem.toml", "--out-dir", "t"]));
    assert!(stderr.contains("tiles of 2 tilings are present (2, 3); say which with --tiles N"), "{stderr}");
    let (stderr, code) =
        stderr_and_code(&raytracer(dir.path(), &["render", "gem.toml", "--out-dir", "t", "--tile", "0/11"]));
    assert_eq!(code, 2);
    assert!(stderr.contains("make 10 bands of 4 rows, so at most 10 tiles"), "{stderr}");
}

#[test]
fn skip_existing_skips_finished_jobs_and_tiles_and_renders_what_changed() {
    let dir = scratch();
    gem_job(dir.path(), "size = [32, 32]");
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "gem.toml", "--json", "--quiet", "--skip-existing", "--out-dir", "o"];
        args.extend_from_slice(extra);
        let out = raytracer(dir.path(), &args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        json_lines(&out.stdout)[0]["status"].as_str().unwrap().to_string()
    };
    assert_eq!(run(&[]), "done");
    assert_eq!(run(&[]), "skipped");
    assert_eq!(run(&["--set", "bounces=1"]), "done", "other settings");
    assert_eq!(run(&["--set", "bounces=1"]), "skipped");
    // zlib's level: the default is level 2, whose record is the one without the key;
    // another level changes the EXR's bytes, so the job renders again.
    let level = |n: u8| format!("exr={{path=\"{{name}}.exr\",zip_level={n}}}");
    assert_eq!(run(&["--set", "bounces=1", "--set", &level(2)]), "skipped", "the default level");
    assert_eq!(run(&["--set", "bounces=1", "--set", &level(1)]), "done", "another zip level");
    assert_eq!(run(&["--set", "bounces=1", "--set", &level(1)]), "skipped");
    assert_eq!(run(&["--set", "bounces=1"]), "done", "back at the default level");
    assert_eq!(run(&["--set", "bounces=1"]), "skipped");
    std::fs::write(dir.path().join("o/gem.png"), b"changed by someone").unwrap();
    assert_eq!(run(&["--set", "bounces=1"]), "done", "an output changed");
    assert_eq!(run(&["--tile", "1/2"]), "done");
    assert_eq!(run(&["--tile", "1/2"]), "skipped");
}

#[test]
fn sigterm_and_sigint_stop_at_once_remove_temporaries_and_exit_143_and_130() {
    for (signal, code) in [("TERM", 143), ("INT", 130)] {
        let dir = scratch();
        gem_job(dir.path(), "size = [1200, 1200]\nsamples = 16\nsampler = \"jittered\"");
        let mut child = Command::new(env!("CARGO_BIN_EXE_raytracer"))
            .current_dir(dir.path())
            .args(["render", "gem.toml", "--out-dir", "o"])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(700));
        assert!(child.try_wait().unwrap().is_none(), "the render ended before the signal");
        let kill = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap();
        assert!(kill.success());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{stderr}");
        assert!(stderr.contains(&format!("raytracer: stopped by SIG{signal}")), "{stderr}");
        let left: Vec<String> = listing(&dir.path().join("o"));
        assert!(left.is_empty(), "files left: {left:?}");
    }
}

#[test]
fn off_a_terminal_progress_comes_as_lines_and_quiet_silences_them() {
    let dir = scratch();
    gem_job(dir.path(), "size = [200, 200]\nsamples = 16\nsampler = \"jittered\"");
    let out =
        raytracer(dir.path(), &["render", "gem.toml", "--out-dir", "o", "--progress-every", "0.05", "--threads", "1"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("gem: ") && l.contains("% (")).collect();
    assert!(!lines.is_empty(), "no progress line in\n{stderr}");
    assert!(lines[0].contains(" of 200 rows) after "), "{}", lines[0]);
    let quiet = raytracer(dir.path(), &["render", "gem.toml", "--out-dir", "o", "--quiet", "--progress-every", "0.05"]);
    assert!(quiet.status.success() && quiet.stderr.is_empty(), "{}", String::from_utf8_lossy(&quiet.stderr));
}

#[test]
fn threads_follow_the_cpu_affinity_and_the_flag() {
    let dir = scratch();
    gem_job(dir.path(), "size = [16, 16]");
    let bin = env!("CARGO_BIN_EXE_raytracer");
    let Ok(out) = Command::new("taskset")
        .current_dir(dir.path())
        .args(["-c", "0", bin, "render", "gem.toml", "--json", "--quiet", "--out-dir", "o"])
        .output()
    else {
        println!("SKIPPED: taskset not found");
        return;
    };
    assert_eq!(json_lines(&out.stdout)[0]["threads"], 1, "one CPU allowed");
    let out = raytracer(dir.path(), &["render", "gem.toml", "--json", "--quiet", "--out-dir", "o", "--threads", "3"]);
    assert_eq!(json_lines(&out.stdout)[0]["threads"], 3);
}

#[test]
fn completions_and_the_man_page_come_from_the_clap_definitions() {
    let dir = scratch();
    let out = raytracer(dir.path(), &["completions", "bash"]);
    let script = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && script.contains("--shard") && script.contains("merge"), "{script}");
    let out = raytracer(dir.path(), &["man"]);
    let page = String::from_utf8_lossy(&out.stdout);
    assert!(page.starts_with(".ie") || page.contains(".TH raytracer"), "{page}");
    for sub in ["render", "plan", "merge", "check"] {
        assert!(page.contains(sub), "{sub} in the man page");
    }
    let out = raytracer(dir.path(), &["man", "render"]);
    let page = String::from_utf8_lossy(&out.stdout);
    assert!(page.contains("raytracer-render") && page.contains("skip\\-existing"), "{page}");
}
