//! Running the `raytracer` binary and comparing images through `imgtool`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A path under the repository root.
pub fn repo(path: &str) -> PathBuf {
    root().join(path)
}

/// The course's scene files (`scenes/course/*.txt`), sorted, without the symlink that
/// gives one of them the seed's spelling.
pub fn course_scenes() -> Vec<PathBuf> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(repo("scenes/course"))
        .expect("scenes/course")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt") && !p.is_symlink())
        .collect();
    scenes.sort();
    scenes
}

/// A fresh temporary folder, removed when dropped.
pub fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new().prefix("raytracer-test-").tempdir().expect("temporary folder")
}

/// Runs the binary with `args` in `cwd`.
pub fn raytracer(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_raytracer")).current_dir(cwd).args(args).output().expect("run raytracer")
}

/// Runs the binary and insists it succeeded, returning stderr.
pub fn raytracer_ok(cwd: &Path, args: &[&str]) -> String {
    let out = raytracer(cwd, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "raytracer {args:?} failed ({:?}):\n{stderr}", out.status.code());
    stderr
}

/// The stderr text and exit code of a run.
pub fn stderr_and_code(out: &Output) -> (String, i32) {
    (String::from_utf8_lossy(&out.stderr).into_owned(), out.status.code().unwrap_or(-1))
}

/// Loads an image through imgtool.
pub fn load(path: &Path) -> imgtool::Image {
    imgtool::load(path).unwrap_or_else(|e| panic!("load {}: {e}", path.display()))
}

/// Counts NaN and infinite values over every channel of an image.
pub fn non_finite(image: &imgtool::Image) -> usize {
    image.channels.iter().map(|c| c.data.iter().filter(|v| !v.is_finite()).count()).sum()
}
