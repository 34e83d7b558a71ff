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

#[test]
fn job_file_errors_name_the_file_and_the_place() {
    let unknown = "unknown field `colour`, expected one of `name`, `scene`, `size`";
    for (name, message) in [
        ("syntax-error", "3:46: invalid basic string, expected `\"`"),
        ("unknown-key", &format!("5:1: {unknown}")[..]),
        ("wrong-type", "4:8: invalid type: string \"big\", expected an array of length 2"),
        ("missing-scene-key", "job 1 (a): missing required key 'scene'"),
        ("missing-size-key", "job 1 (a): missing required key 'size'"),
        ("no-jobs", "the file has no [[job]] entries"),
        ("size-zero", "4:8: size [0, 0] is not a positive image size"),
        ("bounces-negative", "5:11: bounces -1 is outside 0..=64"),
    ] {
        let (stderr, code, files, _) = render(name, &[]);
        let expected = format!("error: tests/bad/jobs/{name}.toml: {message}");
        assert_eq!(code, 2, "{name}: {stderr}");
        assert!(stderr.lines().any(|l| l.starts_with(&expected)), "{name}: expected\n  {expected}\nin\n{stderr}");
        assert!(files.is_empty(), "{name}: {files:?}");
    }
}

#[test]
fn jobs_that_cannot_render_fail_before_writing_anything() {
    for (name, code, message) in [
        ("scene-does-not-exist", 2, "tests/bad/jobs/no-such-scene.txt: No such file or directory (os error 2)"),
        (
            "size-huge",
            2,
            "size 1000000×1000000 (1000000000000 pixels) would need 14901.2 GiB of film; the limits are 268435456 pixels and 16 GiB",
        ),
        (
            "size-huge-antialiased",
            2,
            "size 12000×12000 (144000000 pixels) would need 37.6 GiB of film and filter sums; the limits are 268435456 pixels and 16 GiB",
        ),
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
    let original = std::fs::read(repo("tests/bad/jobs/output-is-input.txt")).unwrap();
    for (name, message) in [
        ("output-is-input", "job 'a': output tests/bad/jobs/output-is-input.txt is an input"),
        ("output-is-job-file", "job 'a': output tests/bad/jobs/output-is-job-file.toml is an input"),
    ] {
        // No --out-dir: the outputs resolve next to the job file, onto the inputs.
        let job = format!("tests/bad/jobs/{name}.toml");
        let (stderr, code) = stderr_and_code(&raytracer(&root(), &["render", &job]));
        assert_input_error((stderr, code, Vec::new()), &format!("error: {job}: {message}"));
    }
    // A mesh is known only once the scene is read: render and check refuse it then.
    let mesh = std::fs::read(repo("tests/bad/jobs/output-is-mesh.obj")).unwrap();
    let job = "tests/bad/jobs/output-is-mesh.toml";
    let message =
        "output tests/bad/jobs/output-is-mesh.obj is an input: a mesh that tests/bad/jobs/output-is-mesh.txt loads";
    let (stderr, code) = stderr_and_code(&raytracer(&root(), &["render", job]));
    assert_input_error((stderr, code, Vec::new()), &format!("error: job 'a': {message}"));
    let out = raytracer(&root(), &["check", job]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{stdout}");
    assert!(stdout.lines().any(|l| l == format!("a: error: {message}")), "{stdout}");
    assert_eq!(std::fs::read(repo("tests/bad/jobs/output-is-mesh.obj")).unwrap(), mesh);
    assert_eq!(listing(&repo("tests/bad/jobs")), before);
    assert_eq!(std::fs::read(repo("tests/bad/jobs/output-is-input.txt")).unwrap(), original);
    let (stderr, code, files, dir) = render("same-output-twice", &[]);
    let expected = format!(
        "error: tests/bad/jobs/same-output-twice.toml: jobs 'a' and 'b' both write {}",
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
