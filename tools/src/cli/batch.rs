//! `imgtool diff --ref-dir A --test-dir B [--glob '*.exr']`: compares files
//! of the same name, prints one row per file, exits with the worst code.
//!
//! A reference without a test image is `missing` (exit 4: the render did not
//! produce it); a test image without a reference is `no-reference` (exit 1,
//! a warning: nothing gates it yet).

use std::path::{Path, PathBuf};

use anyhow::Context;
use imgtool::format_g;

use super::Code;
use super::args::DiffArgs;
use super::diff::{Outcome, Settings, compare_files};

/// One row of the table.
enum Row {
    Compared(Box<Outcome>),
    MissingTest(String),
    MissingReference(String),
}

impl Row {
    fn code(&self) -> Code {
        match self {
            Self::Compared(o) => o.code,
            Self::MissingTest(_) => Code::Unreadable,
            Self::MissingReference(_) => Code::Warn,
        }
    }
}

/// Runs the batch and prints the table (or JSON lines).
pub fn run(a: &DiffArgs) -> anyhow::Result<Code> {
    let settings = Settings::from_args(a)?;
    let (Some(ref_dir), Some(test_dir)) = (&a.ref_dir, &a.test_dir) else {
        anyhow::bail!("batch mode needs --ref-dir and --test-dir");
    };
    // A folder that cannot be listed is unreadable input (4); one that
    // cannot be created for heatmaps is an unwritable output (5).
    let (references, tests) = match (matching_files(ref_dir, &a.glob), matching_files(test_dir, &a.glob)) {
        (Ok(r), Ok(t)) => (r, t),
        (Err(e), _) | (_, Err(e)) => {
            super::report_error(&format!("{e:#}"));
            return Ok(Code::Unreadable);
        }
    };
    if let Some(dir) = &a.diff_out
        && let Err(e) = std::fs::create_dir_all(dir)
    {
        super::report_error(&format!("cannot create heatmap folder {}: {e}", dir.display()));
        return Ok(Code::WriteFailed);
    }
    let mut rows = Vec::new();
    for name in &references {
        if !tests.contains(name) {
            rows.push(Row::MissingTest(name.clone()));
            continue;
        }
        let heatmap = a.diff_out.as_ref().map(|d| d.join(heatmap_name(name)));
        let outcome = compare_files(&ref_dir.join(name), &test_dir.join(name), &settings, heatmap.as_deref());
        rows.push(Row::Compared(Box::new(outcome)));
    }
    for name in tests.iter().filter(|n| !references.contains(n)) {
        rows.push(Row::MissingReference(name.clone()));
    }
    if a.json {
        print_json(&rows, ref_dir, test_dir)?;
    } else {
        print_table(&rows);
    }
    Ok(rows.iter().map(Row::code).max().unwrap_or(Code::Pass))
}

/// `beauty.exr` → `beauty.exr.diff.png` (keeps `a.png` and `a.exr` apart).
fn heatmap_name(name: &str) -> String {
    format!("{name}.diff.png")
}

/// Sorted names of the image files in `dir` whose names match `pattern`.
fn matching_files(dir: &Path, pattern: &str) -> anyhow::Result<Vec<String>> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let Ok(name) = entry.file_name().into_string() else {
            continue;
        };
        let supported = imgtool::Format::from_path(Path::new(&name)).is_ok();
        if supported && entry.path().is_file() && glob_match(pattern, &name) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// Shell-style match of a whole name: `*` any run, `?` any one character.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Classic two-pointer match with backtracking to the last `*`.
    let (mut pi, mut ni) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while ni < n.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == n[ni]) {
            pi += 1;
            ni += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some((pi, ni));
            pi += 1;
        } else if let Some((sp, sn)) = star {
            pi = sp + 1;
            ni = sn + 1;
            star = Some((sp, sn + 1));
        } else {
            return false;
        }
    }
    p[pi..].iter().all(|&c| c == '*')
}

fn print_table(rows: &[Row]) {
    let g = |v: f64| format_g(v, 4);
    outln!("{:<28} {:<12} {:>10} {:>10} {:>10} {:>8} {:>9}", "file", "result", "max", "mean", "rms", "psnr", "%fail");
    for row in rows {
        match row {
            Row::Compared(o) => {
                let name = o.reference.file_name().map(|n| n.to_string_lossy().into_owned());
                let name = name.unwrap_or_default();
                match &o.report {
                    Some(r) => {
                        let m = &r.overall;
                        outln!(
                            "{:<28} {:<12} {:>10} {:>10} {:>10} {:>8} {:>9}",
                            name,
                            o.result,
                            g(m.max_abs),
                            g(m.mean_abs),
                            g(m.rmse),
                            g(m.psnr),
                            format_g(m.percent_over_fail, 3)
                        );
                    }
                    None => outln!("{name:<28} {:<12} {}", o.result, o.error.as_deref().unwrap_or("")),
                }
            }
            Row::MissingTest(name) => outln!("{name:<28} {:<12} not in the test folder", "missing"),
            Row::MissingReference(name) => {
                outln!("{name:<28} {:<12} not in the reference folder", "no-reference");
            }
        }
    }
    let worst = rows.iter().map(Row::code).max().unwrap_or(Code::Pass);
    outln!("{} files, worst: {}", rows.len(), worst.word());
}

fn print_json(rows: &[Row], ref_dir: &Path, test_dir: &Path) -> anyhow::Result<()> {
    for row in rows {
        let line = match row {
            Row::Compared(o) => serde_json::to_string(o)?,
            Row::MissingTest(name) => missing_json(ref_dir.join(name), None, "missing", Code::Unreadable)?,
            Row::MissingReference(name) => {
                missing_json(PathBuf::new(), Some(test_dir.join(name)), "no-reference", Code::Warn)?
            }
        };
        outln!("{line}");
    }
    Ok(())
}

fn missing_json(reference: PathBuf, test: Option<PathBuf>, result: &str, code: Code) -> anyhow::Result<String> {
    Ok(serde_json::to_string(&serde_json::json!({
        "reference": (!reference.as_os_str().is_empty()).then_some(reference),
        "test": test,
        "result": result,
        "exit_code": code as u8,
        "error": format!("{result}: no file of that name on the other side"),
    }))?)
}

#[cfg(test)]
mod tests {
    use super::glob_match;

    #[test]
    fn glob_patterns() {
        assert!(glob_match("*", "a.exr"));
        assert!(glob_match("*.exr", "beauty.exr"));
        assert!(!glob_match("*.exr", "beauty.png"));
        assert!(glob_match("out?_*.tga", "out4_01.tga"));
        assert!(!glob_match("out?_*.tga", "out44_01.tga"));
        assert!(glob_match("*a*b*", "xxaxxbxx"));
        assert!(!glob_match("a", "ab"));
    }
}
