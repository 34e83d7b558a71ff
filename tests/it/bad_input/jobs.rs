//! Bad job files (`tests/bad/jobs/`): TOML errors name the file and `line:col`,
//! semantic ones the job; a job that fails at render time is reported, the others
//! still render, and the summary names it.

use super::{assert_input_error, listing};
use crate::harness::*;

/// Renders `tests/bad/jobs/NAME.toml` with `--out-dir` a fresh folder; returns stderr,
/// the exit code, what appeared there, and the folder (removed when dropped).
fn render(name: &str, extra: &[&str]) -> (String, i32, Vec<String>, tempfile::TempDir) {
    let dir = scratch();
    let out = dir.path().to_str().unwrap().to_string();
    let job = format!("tests/bad/jobs/{name}.toml");
    let mut args = vec!["render", job.as_str(), "--out-dir", out.as_str()];
    args.extend_from_slice(extra);
    let (stderr, code) = stderr_and_code(&raytracer(&root(), &args));
    let files = listing(dir.path());
    (stderr, code, files, dir)
}

/// The job keys, as listed in unknown-key messages.
const KEYS: &str = "name, scene, size, shadows, bounces, weight, weight_norm, shade_back, specular, samples, sampler, filter, adaptive, target, suffix, passes, exr, ldr, passes_ldr, tonemap, depth, normals, metadata, transparent_background, allow_outside_out_dir";

#[test]
fn job_file_errors_name_the_file_and_the_place() {
    for (name, message) in [
        ("syntax-error", "3:46: invalid basic string, expected `\"`".to_string()),
        ("unknown-key", format!("5:1: unknown key 'colour'; the keys are {KEYS}")),
        ("misspelt-key", format!("5:1: unknown key 'bouncez' (did you mean 'bounces'?); the keys are {KEYS}")),
        (
            "misspelt-pass",
            "5:21: passes: 'shadwo' is not one of beauty, direct, reflection, transmission, background, shadow, N, Z, \
             P, albedo, diffuse_direct, specular_direct, crypto_object, crypto_material, samples, noise (did you mean 'shadow'?)"
                .into(),
        ),
        ("job-setting-at-top-level", "1:1: 'bounces' is a job setting: put it under [defaults] or a [[job]]".into()),
        ("wrong-type", "4:8: size: expected an array, found \"big\"".into()),
        (
            "size-three-elements",
            "4:8: size: expected an array of two whole numbers [width, height], found 3 elements".into(),
        ),
        ("missing-scene-key", "1:1: job 'a': missing required key 'scene'".into()),
        ("missing-size-key", "1:1: job 'a': missing required key 'size'".into()),
        ("no-jobs", "1:1: the file has no [[job]] entries".into()),
        ("size-zero", "4:8: size [0, 0] is not a positive image size".into()),
        ("bounces-negative", "5:11: bounces -1 is outside 0..=64".into()),
        ("transparent-background-not-bool", "5:26: transparent_background: expected true or false, found 3".into()),
        ("zip-level-out-of-range", "5:37: exr.zip_level 10 is not a zlib level (1 fastest to 9 smallest)".into()),
        (
            "zip-level-without-zip",
            "5:7: job 'a': exr: zip_level 4 applies to compression \"zip\" and \"zips\", not \"piz\"".into(),
        ),
        ("not-utf8", "4:20: this is not text (invalid UTF-8 byte)".into()),
        ("control-character-name", "2:8: name 'a\\0b' holds a control character".into()),
        (
            "unknown-placeholder",
            "5:7: job 'a': ldr: unknown placeholder {nme} in '{nme}.tga' (did you mean '{name}'?); \
             the placeholders are {suffix}, {bounces}, {weight}, {samples}, {name}"
                .into(),
        ),
        ("sweep-too-large", "2:1: the file makes 270400 jobs; at most 100000 are allowed".into()),
        (
            "sweep-unnamed",
            "3:8: a sweep's jobs need names of their own: put {suffix} (with a suffix list) or each of {bounces}, \
             {weight} in the name"
                .into(),
        ),
        (
            "size-huge",
            "4:8: job 'a': size 1000000×1000000 (1000000000000 pixels) would need 14901.2 GiB of film; \
             the limits are 268435456 pixels and 16 GiB"
                .into(),
        ),
        (
            "size-huge-antialiased",
            "8:8: job 'a': size 1000×159000 (159000000 pixels) would need 16.0 GiB of film and filter sums; \
             the limits are 268435456 pixels and 16 GiB"
                .into(),
        ),
    ] {
        let (stderr, code, files, _) = render(name, &[]);
        let expected = format!("error: tests/bad/jobs/{name}.toml:{message}");
        assert_eq!(code, 2, "{name}: {stderr}");
        assert!(stderr.lines().any(|l| l == expected), "{name}: expected\n  {expected}\nin\n{stderr}");
        assert!(files.is_empty(), "{name}: {files:?}");
    }
}

#[test]
fn outputs_outside_the_output_folder_are_refused_at_load() {
    let outside = "is outside the output folder OUT; write inside it, or set allow_outside_out_dir = true";
    let mut escapes = Vec::new();
    for (name, message) in [
        ("name-escapes", "6:7: job '../../esc': exr output ESCAPED"),
        ("absolute-output", "6:7: job 'a': ldr output /tmp/raytracer-absolute-output.tga"),
    ] {
        let (stderr, code, files, dir) = render(name, &[]);
        // `OUT/../../esc.exr`, resolved: two folders up from wherever the scratch folder is.
        let escaped = dir.path().ancestors().nth(2).unwrap_or(std::path::Path::new("/")).join("esc.exr");
        let out = dir.path().to_str().unwrap();
        let message = message.replace("ESCAPED", escaped.to_str().unwrap());
        let expected = format!("error: tests/bad/jobs/{name}.toml:{message} {}", outside.replace("OUT", out));
        assert_eq!(code, 2, "{name}: {stderr}");
        assert!(stderr.lines().any(|l| l == expected), "{name}: expected\n  {expected}\nin\n{stderr}");
        assert!(files.is_empty(), "{name}: {files:?}");
        escapes.push(escaped);
    }
    escapes.push("/tmp/raytracer-absolute-output.tga".into());
    assert!(escapes.iter().all(|p| !p.exists()), "{escapes:?}");
    // Any extension but .exr for the EXR could replace any file with EXR bytes.
    let (stderr, code, files, dir) = render("exr-not-exr", &[]);
    let expected = format!(
        "error: tests/bad/jobs/exr-not-exr.toml:6:7: job 'a': exr output {}/victim.conf must end in .exr",
        dir.path().display()
    );
    assert_input_error((stderr, code, files), &expected);
}

#[test]
fn jobs_that_cannot_render_fail_before_writing_anything() {
    for (name, code, message) in [
        ("scene-does-not-exist", 2, "tests/bad/jobs/no-such-scene.txt: No such file or directory (os error 2)"),
        (
            "missing-output-folder",
            1,
            "OUT/no/such/folder/a.tga: cannot write into OUT/no/such/folder: No such file or directory",
        ),
        ("read-only-output-folder", 1, "/proc/raytracer-a.tga: cannot write into /proc: "),
    ] {
        let (stderr, got, files, dir) = render(name, &[]);
        let expected = format!("error: job 'a': {}", message.replace("OUT", dir.path().to_str().unwrap()));
        assert_eq!(got, code, "{name}: {stderr}");
        assert!(stderr.lines().any(|l| l.starts_with(&expected)), "{name}: expected\n  {expected}\nin\n{stderr}");
        assert!(stderr.lines().any(|l| l == "1 of 1 jobs failed: a"), "{name}: {stderr}");
        assert!(files.is_empty(), "{name}: {files:?}");
    }
}

#[test]
fn a_read_only_folder_is_refused_before_rendering() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch();
    let locked = dir.path().join("locked");
    std::fs::create_dir(&locked).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(locked.join("probe"), b"").is_ok() {
        eprintln!("skipped: permissions do not stop this user (root) from writing; /proc stands in above");
        return;
    }
    let toml = format!(
        "[[job]]\nname = \"a\"\nscene = {:?}\nsize = [8, 8]\nldr = [\"locked/a.tga\"]\n",
        repo("scenes/course/scene1_01.txt").to_str().unwrap()
    );
    std::fs::write(dir.path().join("jobs.toml"), toml).unwrap();
    let (stderr, code) = stderr_and_code(&raytracer(dir.path(), &["render", "jobs.toml"]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("cannot write into ") && stderr.contains("Permission denied"), "{stderr}");
    assert!(listing(&locked).is_empty());
}

#[test]
fn outputs_over_inputs_or_over_each_other_are_refused_at_load() {
    let before = listing(&repo("tests/bad/jobs"));
    let original = std::fs::read(repo("tests/bad/jobs/output-is-input.tga")).unwrap();
    for (job, message) in [
        (
            "tests/bad/jobs/output-is-input.toml",
            "7:7: job 'a': output tests/bad/jobs/output-is-input.tga is an input: the scene",
        ),
        (
            "tests/bad/jobs/output-is-job-file.png",
            "6:7: job 'a': output tests/bad/jobs/output-is-job-file.png is an input: the job file",
        ),
    ] {
        // No --out-dir: the outputs resolve next to the job file, onto the inputs.
        let (stderr, code) = stderr_and_code(&raytracer(&root(), &["render", job]));
        assert_input_error((stderr, code, Vec::new()), &format!("error: {job}:{message}"));
    }
    // The same with --out-dir naming the job file's folder through another spelling.
    let (stderr, code) = stderr_and_code(&raytracer(
        &root(),
        &["render", "tests/bad/jobs/output-is-input.toml", "--out-dir", "tests/bad/../bad/jobs/."],
    ));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("is an input: the scene"), "{stderr}");
    // A mesh is known only once the scene is read: render and check refuse it then.
    let mesh = std::fs::read(repo("tests/bad/jobs/output-is-mesh.png")).unwrap();
    let job = "tests/bad/jobs/output-is-mesh.toml";
    let message = "job 'a': output tests/bad/jobs/output-is-mesh.png is an input: a mesh that tests/bad/jobs/output-is-mesh.txt loads";
    let (stderr, code) = stderr_and_code(&raytracer(&root(), &["render", job]));
    assert_input_error((stderr, code, Vec::new()), &format!("error: job 'a': {message}"));
    let out = raytracer(&root(), &["check", job]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{stdout}");
    assert!(stdout.lines().any(|l| l == format!("a: error: {message}")), "{stdout}");
    assert_eq!(std::fs::read(repo("tests/bad/jobs/output-is-mesh.png")).unwrap(), mesh);
    assert_eq!(listing(&repo("tests/bad/jobs")), before);
    assert_eq!(std::fs::read(repo("tests/bad/jobs/output-is-input.tga")).unwrap(), original);
    let (stderr, code, files, dir) = render("same-output-twice", &[]);
    let expected = format!(
        "error: tests/bad/jobs/same-output-twice.toml:4:7: job 'a' (ldr) and job 'b' (ldr) both write {}",
        dir.path().join("same.tga").display()
    );
    assert_input_error((stderr, code, files), &expected);
}

#[test]
fn one_bad_job_is_reported_and_the_others_still_render() {
    let (stderr, code, files, dir) = render("one-bad-job-of-three", &[]);
    assert_eq!(code, 2, "{stderr}");
    let error = "error: job 'broken': tests/bad/jobs/no-such-scene.txt: No such file or directory (os error 2)";
    assert!(stderr.lines().any(|l| l == error), "{stderr}");
    assert!(stderr.lines().any(|l| l == "1 of 3 jobs failed: broken"), "{stderr}");
    assert_eq!(files, ["first.exr", "first.tga", "last.exr", "last.tga"]);
    for exr in ["first.exr", "last.exr"] {
        assert_eq!(non_finite(&load(&dir.path().join(exr))), 0, "{exr}: NaN or Inf in a pass");
    }
    let (stderr, code, files, _) = render("one-bad-job-of-three", &["--fail-fast"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.lines().any(|l| l == "1 of 3 jobs failed: broken"), "{stderr}");
    assert_eq!(files, ["first.exr", "first.tga"]);
}

/// Issue 12 (sibling of the scene fuzz crash): a pasted megabyte in a flag, a key, a
/// value or a job name is repeated in the message cut to 80 characters, once.
#[test]
fn long_user_text_is_echoed_cut() {
    let long = |c: &str| c.repeat(3000);
    let (value, key, name) = (format!("bounces={}", long("9")), format!("{}=2", long("b")), long("j"));
    let quoted_name = format!("name=\"{}\"", long("n"));
    let cases: [&[&str]; 4] =
        [&["--set", &value], &["--set", &key], &["--job", &name], &["--set", &quoted_name, "--job", "output4_01"]];
    for extra in cases {
        let dir = scratch();
        let mut args = vec!["render", "configs/assignment4.toml", "--out-dir", dir.path().to_str().unwrap()];
        args.extend_from_slice(extra);
        let (stderr, code) = stderr_and_code(&raytracer(&root(), &args));
        let line = stderr.lines().find(|l| l.starts_with("error: ")).unwrap_or_else(|| panic!("{stderr}"));
        eprintln!("{} characters: {}…", line.chars().count(), line.chars().take(120).collect::<String>());
        assert_eq!(code, 2, "{stderr}");
        assert!(line.chars().count() < 600, "{line}");
        let longest_run =
            line.chars().collect::<Vec<_>>().chunk_by(|a, b| a == b).map(<[char]>::len).max().unwrap_or(0);
        assert!(line.contains('…') && longest_run <= 80, "{line}");
        assert!(listing(dir.path()).is_empty());
    }
}
