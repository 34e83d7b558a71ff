//! The 27 seed renders with Blinn specular against the course's reference images.
//!
//! Metric (issue 2): mean absolute difference over all channels ≤ 0.15 on the 0–255
//! scale, and at most 0.25 % of pixels with any channel off by more than 16/255.

use crate::harness::*;
use imgtool::diff::{DiffOptions, compare};

const MAX_MEAN_ABS_255: f64 = 0.15;
const MAX_PERCENT_OVER_16: f64 = 0.25;

#[test]
fn blinn_renders_match_the_course_references() {
    let dir = scratch();
    let out = dir.path().to_str().unwrap();
    raytracer_ok(&root(), &["render", "configs/course-reference.toml", "--out-dir", out]);
    let options = DiffOptions {
        fail: 16.0 / 255.0,
        fail_percent: MAX_PERCENT_OVER_16,
        warn: 16.0 / 255.0,
        warn_percent: MAX_PERCENT_OVER_16,
        ..DiffOptions::default()
    };
    let mut failures = Vec::new();
    let mut references: Vec<_> =
        std::fs::read_dir(repo("tests/references/course")).unwrap().map(|e| e.unwrap().path()).collect();
    references.sort();
    assert_eq!(references.len(), 27);
    for reference in &references {
        let name = reference.file_name().unwrap().to_str().unwrap();
        let test = load(&dir.path().join(name));
        let exr = load(&dir.path().join(name.replace(".tga", ".exr")));
        assert_eq!(non_finite(&exr), 0, "{name}: NaN or Inf in the EXR");
        let report = compare(&load(reference), &test, &options).unwrap();
        let mean_255 = report.overall.mean_abs * 255.0;
        let percent = report.overall.percent_over_fail;
        println!(
            "{name}: mean abs {mean_255:.4}/255, {percent:.3}% pixels off by > 16, max {:.1}/255",
            report.overall.max_abs * 255.0
        );
        if mean_255 > MAX_MEAN_ABS_255 || percent > MAX_PERCENT_OVER_16 {
            failures.push(format!("{name}: mean {mean_255:.4}, {percent:.3}%"));
        }
    }
    assert!(failures.is_empty(), "images off the reference: {failures:#?}");
}
