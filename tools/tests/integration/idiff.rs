//! Agreement with a real client: OpenImageIO's `idiff` (and `oiiotool --ch`
//! to extract EXR layers). For each pair our mean, RMS, PSNR and max error
//! must print as the same digits `idiff` prints (6 significant, `%g`), the
//! max must be at the same pixel and channel, the fail counts must match,
//! and for a grid of thresholds our exit code must equal idiff's.
//!
//! Where idiff 2.4 departs from its own documentation we follow the
//! documentation, and the test says so: a size mismatch is exit 3 for us
//! ("the images weren't the same size"), while 2.4 compares the union and
//! exits 2.
//!
//! Without `idiff` installed these tests print a message and pass, except
//! under CI (`CI=true`) where they fail.

use std::path::{Path, PathBuf};
use std::process::Command;

use imgtool::SampleType::{F16, F32};
use imgtool::format_g;

use crate::harness::*;

/// What idiff printed.
#[derive(Debug)]
struct Idiff {
    code: i32,
    mean: String,
    rms: String,
    psnr: String,
    max: String,
    max_at: Option<(usize, usize, String)>,
    nwarn: usize,
    nfail: usize,
}

fn run_idiff(idiff: &Path, a: &Path, b: &Path, extra: &[&str]) -> Idiff {
    let out = Command::new(idiff).arg("-v").args(extra).arg(a).arg(b).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let field = |label: &str| -> String {
        text.lines()
            .find_map(|l| l.trim().strip_prefix(label))
            .map(|rest| rest.split_whitespace().next().unwrap_or("").to_string())
            .unwrap_or_else(|| panic!("no `{label}` in idiff output:\n{text}"))
    };
    let max_at = text.lines().find_map(|l| {
        let (_, at) = l.split_once(" @ (")?;
        let inside = at.split(')').next()?;
        let parts: Vec<&str> = inside.split(", ").collect();
        Some((parts[0].parse().ok()?, parts[1].parse().ok()?, parts[2].to_string()))
    });
    // "N pixels (P%) over T": the warning count, then the failure count.
    let counts: Vec<usize> = text
        .lines()
        .filter(|l| l.contains(" pixels (") && l.contains(" over "))
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    let [nwarn, nfail] = counts[..] else {
        panic!("no warning and failure counts in idiff output:\n{text}");
    };
    Idiff {
        code: out.status.code().unwrap_or(-1),
        mean: field("Mean error = "),
        rms: field("RMS error = "),
        psnr: field("Peak SNR = "),
        max: field("Max error  = "),
        max_at,
        nwarn,
        nfail,
    }
}

/// Our JSON for the same pair (with extra selection arguments).
fn ours(a: &Path, b: &Path, extra: &[&str]) -> (i32, serde_json::Value) {
    let mut args = vec!["diff".as_ref(), a.as_os_str(), b.as_os_str(), "--json".as_ref()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let out = imgtool(&args);
    let v = serde_json::from_str(stdout(&out).trim()).unwrap_or_else(|e| panic!("{e}: {}", stdout(&out)));
    (code(&out), v)
}

fn number(v: &serde_json::Value) -> f64 {
    // JSON has no infinity: a null PSNR means identical images.
    v.as_f64().unwrap_or(f64::INFINITY)
}

/// Asserts the printed metrics agree for one pair.
fn assert_metrics_agree(idiff: &Path, a: &Path, b: &Path, ours_extra: &[&str], case: &str) {
    let theirs = run_idiff(idiff, a, b, &[]);
    let (our_code, v) = ours(a, b, ours_extra);
    let o = &v["report"]["overall"];
    let g = |key: &str| format_g(number(&o[key]), 6);
    assert_eq!(g("mean_abs"), theirs.mean, "{case}: mean");
    assert_eq!(g("rmse"), theirs.rms, "{case}: RMS");
    assert_eq!(g("psnr"), theirs.psnr, "{case}: PSNR");
    assert_eq!(g("max_abs"), theirs.max, "{case}: max");
    if let Some((x, y, channel)) = &theirs.max_at {
        assert_eq!(o["max_x"].as_u64(), Some(*x as u64), "{case}: max x");
        assert_eq!(o["max_y"].as_u64(), Some(*y as u64), "{case}: max y");
        assert_eq!(o["max_channel"].as_str(), Some(channel.as_str()), "{case}: max channel");
    }
    assert_eq!(o["pixels_over_fail"].as_u64(), Some(theirs.nfail as u64), "{case}: fail count");
    assert_eq!(our_code, theirs.code, "{case}: verdict with default thresholds");
}

/// The pairs: (name, reference, test).
fn make_pairs(dir: &Path) -> Vec<(&'static str, PathBuf, PathBuf)> {
    let mut pairs = Vec::new();
    let (w, h) = (64, 48);
    let base = gradient_rgb8(w, h);
    let mut one_off = base.clone();
    one_off[(10 * w + 20) * 3 + 1] ^= 0x55;
    let mut noise = Noise::new(7);
    let many_off: Vec<u8> = base
        .iter()
        .map(|&b| if noise.next() < 0.3 { b.saturating_add((noise.next() * 40.0) as u8) } else { b })
        .collect();
    let png = |name: &str, rgb: &[u8]| {
        let p = dir.join(name);
        imgtool::write_png(&p, w, h, rgb).unwrap();
        p
    };
    let tga = |name: &str, rgb: &[u8]| {
        let p = dir.join(name);
        imgtool::write_tga(&p, w, h, rgb).unwrap();
        p
    };
    pairs.push(("identical png", png("base.png", &base), png("base2.png", &base)));
    pairs.push(("one pixel off png", png("base.png", &base), png("one.png", &one_off)));
    pairs.push(("many pixels off png", png("base.png", &base), png("many.png", &many_off)));
    pairs.push(("many pixels off tga", tga("base.tga", &base), tga("many.tga", &many_off)));
    // HDR: values up to ~50 in half and float channels, so PSNR's peak is
    // the largest value, not 1.
    let hdr_chans = [("R", F16), ("G", F16), ("B", F32)];
    let hdr = |seed: u64, jitter: f32| {
        let mut n = Noise::new(seed);
        let mut j = Noise::new(seed + 100);
        make_image(w, h, &hdr_chans, move |_, _| {
            let v = n.next();
            let base = v * v * 50.0;
            base + if j.next() < 0.5 { jitter * j.next() } else { 0.0 }
        })
    };
    let (hr, ht) = (dir.join("hdr_ref.exr"), dir.join("hdr_test.exr"));
    write_exr(&hr, &hdr(3, 0.0));
    write_exr(&ht, &hdr(3, 0.3));
    pairs.push(("hdr exr", hr, ht));
    pairs
}

#[test]
fn metrics_equal_idiffs_printed_figures() {
    let Some(idiff) = oiio_tool("idiff") else { return };
    let dir = scratch("idiff-metrics");
    for (case, a, b) in make_pairs(&dir) {
        assert_metrics_agree(&idiff, &a, &b, &[], case);
    }
}

/// Writes a multilayer single-part EXR pair and returns their paths.
fn layered_pair(dir: &Path) -> (PathBuf, PathBuf) {
    let chans = LAYERED;
    let image = |seed: u64, jitter: f32| {
        let mut n = Noise::new(seed);
        let mut j = Noise::new(seed + 1);
        make_image(40, 30, &chans, move |c, _| {
            let v = n.next() * if c < 7 { 4.0 } else { 2.0 } - if c >= 7 { 1.0 } else { 0.0 };
            v + if j.next() < 0.2 { jitter * (j.next() - 0.5) } else { 0.0 }
        })
    };
    let (r, t) = (dir.join("layers_ref.exr"), dir.join("layers_test.exr"));
    write_exr(&r, &image(11, 0.0));
    write_exr(&t, &image(11, 0.2));
    (r, t)
}

#[test]
fn exr_layers_extracted_by_oiiotool_agree() {
    let (Some(idiff), Some(oiiotool)) = (oiio_tool("idiff"), oiio_tool("oiiotool")) else {
        return;
    };
    let dir = scratch("idiff-layers");
    let (r, t) = layered_pair(&dir);
    let extract = |src: &Path, spec: &str, out: &str| {
        let out = dir.join(out);
        let status = Command::new(&oiiotool).arg(src).args(["--ch", spec, "-o"]).arg(&out).status().unwrap();
        assert!(status.success(), "oiiotool --ch {spec}");
        out
    };
    let direct = "R=direct.R,G=direct.G,B=direct.B";
    let (dr, dt) = (extract(&r, direct, "dr.exr"), extract(&t, direct, "dt.exr"));
    // idiff on the extracted layer = ours on the full files with --layer.
    let theirs = run_idiff(&idiff, &dr, &dt, &[]);
    let (code, v) = ours(&r, &t, &["--layer", "direct"]);
    let o = &v["report"]["overall"];
    assert_eq!(format_g(number(&o["mean_abs"]), 6), theirs.mean, "direct mean");
    assert_eq!(format_g(number(&o["rmse"]), 6), theirs.rms, "direct RMS");
    assert_eq!(format_g(number(&o["psnr"]), 6), theirs.psnr, "direct PSNR");
    assert_eq!(format_g(number(&o["max_abs"]), 6), theirs.max, "direct max");
    assert_eq!(code, theirs.code);
    // Our own extraction (convert --layer) agrees with oiiotool's too.
    let (cr, ct) = (dir.join("cr.exr"), dir.join("ct.exr"));
    for (src, dst) in [(&r, &cr), (&t, &ct)] {
        let out =
            imgtool(&["convert".as_ref(), src.as_os_str(), dst.as_os_str(), "--layer".as_ref(), "direct".as_ref()]);
        assert_eq!(crate::harness::code(&out), 0);
    }
    assert_metrics_agree(&idiff, &cr, &ct, &[], "convert --layer direct");
    // A single channel: shadow.Y (oiiotool keeps its name).
    let (sr, st) = (extract(&r, "shadow.Y", "sr.exr"), extract(&t, "shadow.Y", "st.exr"));
    let theirs = run_idiff(&idiff, &sr, &st, &[]);
    let (_, v) = ours(&r, &t, &["--channels", "shadow.Y"]);
    let o = &v["report"]["overall"];
    assert_eq!(format_g(number(&o["rmse"]), 6), theirs.rms, "shadow RMS");
    assert_eq!(format_g(number(&o["max_abs"]), 6), theirs.max, "shadow max");
    if let Some((x, y, _)) = theirs.max_at {
        assert_eq!((o["max_x"].as_u64(), o["max_y"].as_u64()), (Some(x as u64), Some(y as u64)));
    }
}

/// The verdict `idiff`'s documentation gives for its own printed counts:
/// fail if more than P% of pixels fail or the max exceeds the hard limit;
/// otherwise warn likewise; otherwise pass (exit 2, 1, 0).
fn documented_code(t: &Idiff, npels: usize, opts: &[&str]) -> i32 {
    let opt = |name: &str, default: f64| {
        opts.iter().position(|o| *o == name).map_or(default, |i| opts[i + 1].parse().unwrap())
    };
    let max: f64 = t.max.parse().unwrap();
    let npels = npels as f64;
    if t.nfail as f64 > opt("-failpercent", 0.0) / 100.0 * npels || max > opt("-hardfail", f64::INFINITY) {
        2
    } else if t.nwarn as f64 > opt("-warnpercent", 0.0) / 100.0 * npels || max > opt("-hardwarn", f64::INFINITY) {
        1
    } else {
        0
    }
}

#[test]
fn verdicts_agree_over_a_grid_of_thresholds() {
    let Some(idiff) = oiio_tool("idiff") else { return };
    let dir = scratch("idiff-verdicts");
    let pairs = make_pairs(&dir);
    let grid: [&[&str]; 10] = [
        &[],
        &["-fail", "0.2", "-warn", "0.01"],
        &["-fail", "0.01", "-warn", "0.2"],
        &["-fail", "0.004", "-failpercent", "10"],
        &["-fail", "0.004", "-failpercent", "10", "-hardfail", "0.1"],
        &["-fail", "0.004", "-failpercent", "50", "-warn", "0.004", "-warnpercent", "40"],
        &["-fail", "0.01", "-failpercent", "10", "-warn", "0.5", "-hardwarn", "0.1"],
        &["-fail", "1", "-warn", "1", "-hardwarn", "0.05"],
        &["-fail", "100", "-warn", "100"],
        &["-fail", "0.3", "-failpercent", "0.01", "-warn", "0.3"],
    ];
    // idiff takes about half a second to start (it links ~270 libraries),
    // so its runs go in parallel; ours take milliseconds.
    let jobs: Vec<(&str, &PathBuf, &PathBuf, &[&str])> = pairs
        .iter()
        .filter(|(case, ..)| !case.contains("tga") && !case.contains("identical"))
        .flat_map(|(case, a, b)| grid.iter().map(move |g| (*case, a, b, *g)))
        .collect();
    let results: Vec<Idiff> = std::thread::scope(|scope| {
        let idiff = &idiff;
        let handles: Vec<_> = jobs
            .chunks(jobs.len().div_ceil(6))
            .map(|chunk| {
                scope.spawn(move || chunk.iter().map(|(_, a, b, g)| run_idiff(idiff, a, b, g)).collect::<Vec<_>>())
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let mut divergences = 0;
    for ((case, a, b, idiff_args), theirs) in jobs.iter().zip(results) {
        let npels = imgtool::load(a).map(|i| i.width * i.height).unwrap();
        // Same option names, with two dashes.
        let ours_args: Vec<String> =
            idiff_args.iter().map(|s| if s.starts_with('-') { format!("-{s}") } else { s.to_string() }).collect();
        let mut args = vec!["diff".to_string(), a.display().to_string(), b.display().to_string()];
        args.extend(ours_args);
        let out = imgtool(&args);
        let documented = documented_code(&theirs, npels, idiff_args);
        let what = format!(
            "{case} {idiff_args:?}: idiff exit {}, counts warn {} fail {}",
            theirs.code, theirs.nwarn, theirs.nfail
        );
        assert_eq!(code(&out), documented, "ours vs documented, {what}\n{}", stdout(&out));
        if theirs.code != documented {
            // idiff 2.4 only warns when some pixel is over the *fail*
            // threshold (within -failpercent): a warn threshold below the
            // fail threshold, or -hardwarn alone, never warns there. Its
            // documentation says it does; we follow the documentation.
            assert!(documented == 1 && theirs.nfail == 0 && theirs.code == 0, "unexpected divergence: {what}");
            eprintln!("known idiff 2.4 divergence (warn below fail): {what}");
            divergences += 1;
        }
    }
    eprintln!("{divergences} verdicts where idiff 2.4 departs from its documentation");
}

#[test]
fn size_mismatch_follows_the_documentation_not_idiff_2_4() {
    let Some(idiff) = oiio_tool("idiff") else { return };
    let dir = scratch("idiff-size");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    imgtool::write_png(&a, 8, 8, &gradient_rgb8(8, 8)).unwrap();
    imgtool::write_png(&b, 8, 6, &gradient_rgb8(8, 6)).unwrap();
    let theirs = Command::new(&idiff).arg(&a).arg(&b).output().unwrap().status.code();
    // idiff documents exit 3 for images of different sizes; 2.4 compares
    // the union of both and exits 2. We exit 3, as documented.
    assert!(matches!(theirs, Some(2) | Some(3)), "idiff exit {theirs:?}");
    let out = imgtool(&["diff".as_ref(), a.as_os_str(), b.as_os_str()]);
    assert_eq!(code(&out), 3);
}
