//! The streamed film (issue 15): a render hands its rows on as strips while it goes,
//! and the files take them as they come. Held against the whole-film path
//! (`render_unstreamed`: every band rendered before any is summed), the strips are
//! the same bits for every sampler, filter and pass set, at any thread count and for
//! any range of rows; the files a job writes while rendering are the bytes the
//! whole-film writers give; strips do not grow with the image's height; and a writer
//! completes its files once closed, before it is waited for.

use crate::harness::*;
use raytracer::aov::{Aov, PassSet};
use raytracer::film::{Film, FilmSpec, Strip};
use raytracer::filter::Filter;
use raytracer::render::{render_strips, render_unstreamed};
use raytracer::sampler::SamplerKind;
use raytracer::settings::RenderSettings;
use raytracer::world::World;
use std::convert::Infallible;
use std::ops::Range;

fn bits(film: &Film) -> Vec<Vec<u32>> {
    film.planes.iter().map(|p| p.data.iter().map(|v| v.to_bits()).collect()).collect()
}

/// The strips of a streamed render of `rows` on `threads` threads, checked to come
/// in order, each starting where the one before ended.
fn strips(
    world: &World,
    settings: &RenderSettings,
    size: (u32, u32),
    rows: Range<u32>,
    spec: FilmSpec,
    threads: usize,
) -> Vec<Strip> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut out: Vec<Strip> = Vec::new();
    pool.install(|| {
        render_strips(world, settings, size, rows.clone(), spec, &|_| {}, &mut |strip| {
            out.push(strip);
            Ok::<(), Infallible>(())
        })
        .unwrap()
    });
    let mut next = rows.start;
    for strip in &out {
        assert_eq!(strip.first_row, next, "strips must come top to bottom without a gap");
        assert!(strip.film.height > 0);
        next += strip.film.height;
    }
    assert_eq!(next, rows.end, "the strips must cover every row");
    out
}

fn stacked(strips: Vec<Strip>, width: u32, spec: FilmSpec) -> Film {
    let mut film = Film::with_spec(width, 0, spec);
    strips.into_iter().for_each(|s| film.append(s.film));
    film
}

/// Every sampler with every filter kind at two sizes, and the default centre sample.
fn samplings() -> Vec<RenderSettings> {
    let base =
        RenderSettings { shadows: true, shade_back: true, bounces: 3, weight: 0.01, ..RenderSettings::default() };
    let filters = [
        Filter::Box { radius: 0.5 },
        Filter::Box { radius: 1.5 },
        Filter::Tent { radius: 1.0 },
        Filter::Tent { radius: 2.5 },
        Filter::Gaussian { sigma: 0.5 },
        Filter::Gaussian { sigma: 1.2 },
    ];
    let mut out = vec![base];
    for (sampler, samples) in [(SamplerKind::Uniform, 4), (SamplerKind::Random, 3), (SamplerKind::Jittered, 4)] {
        for filter in filters {
            out.push(RenderSettings { samples, sampler, filter, ..base });
        }
    }
    out
}

/// Every pass (both alpha modes), the beauty alone, and the passes that are not
/// averaged (Z and P from the nearest sample, the Cryptomatte ids).
fn spec_sets() -> Vec<FilmSpec> {
    let unaveraged: PassSet = [Aov::Depth, Aov::Position, Aov::CryptoObject, Aov::CryptoMaterial].into_iter().collect();
    vec![
        FilmSpec::opaque(PassSet::all()),
        FilmSpec { passes: PassSet::all(), transparent_background: true },
        FilmSpec::opaque(PassSet::BEAUTY),
        FilmSpec::opaque(unaveraged),
    ]
}

#[test]
fn streamed_strips_are_the_whole_film_for_every_sampler_filter_pass_set_and_thread_count() {
    // Tall enough for several waves of bands at these widths (an image of at most 256
    // rows is one wave).
    let size = (13, 300);
    let desc = raytracer::scene::load(&repo("scenes/course/scene4_14_faceted_gem.txt")).unwrap();
    let world = World::build(&desc, size.0, size.1).unwrap();
    let mut compared = 0;
    for settings in samplings() {
        for spec in spec_sets() {
            let whole = bits(&render_unstreamed(&world, &settings, size, 0..size.1, spec).0);
            for threads in [1, 2, 5] {
                let streamed = strips(&world, &settings, size, 0..size.1, spec, threads);
                let what = format!(
                    "{:?} ×{} {:?}, {spec:?}, {threads} threads",
                    settings.sampler, settings.samples, settings.filter
                );
                assert!(streamed.len() > 1, "{what}: the render came in one strip, so nothing streamed");
                assert!(
                    bits(&stacked(streamed, size.0, spec)) == whole,
                    "{what}: the strips differ from the whole film"
                );
                compared += 1;
            }
        }
    }
    eprintln!("{compared} streamed renders equal their whole films bit for bit");
}

#[test]
fn a_range_of_rows_streams_the_rows_of_the_whole_film() {
    // A farm tile: rows 37..101 of 150, cut off band boundaries, with a halo traced.
    let size = (19, 150);
    let desc = raytracer::scene::load(&repo("scenes/course/scene4_09_transparent_sphere_2.0.txt")).unwrap();
    let world = World::build(&desc, size.0, size.1).unwrap();
    for settings in samplings().into_iter().step_by(3) {
        let spec = FilmSpec::opaque(PassSet::all());
        let whole = render_unstreamed(&world, &settings, size, 0..size.1, spec).0;
        for rows in [37..101, 0..9, 141..150] {
            let streamed = stacked(strips(&world, &settings, size, rows.clone(), spec, 2), size.0, spec);
            assert!(bits(&streamed) == bits(&whole.rows(rows.clone())), "{settings:?}: rows {rows:?} differ");
        }
    }
}

#[test]
fn strips_do_not_grow_with_the_image_height() {
    // What a render holds is a few strips: their height must not follow the image's.
    let desc = raytracer::scene::load(&repo("scenes/course/scene4_14_faceted_gem.txt")).unwrap();
    let tent = RenderSettings {
        samples: 4,
        sampler: SamplerKind::Jittered,
        filter: Filter::Tent { radius: 1.5 },
        ..RenderSettings::default()
    };
    for settings in [RenderSettings::default(), tent] {
        let tallest = |height: u32| {
            let world = World::build(&desc, 16, height).unwrap();
            let s = strips(&world, &settings, (16, height), 0..height, FilmSpec::opaque(PassSet::all()), 2);
            (s.len(), s.iter().map(|s| s.film.height).max().unwrap())
        };
        let ((short_count, short_tallest), (tall_count, tall_tallest)) = (tallest(300), tallest(1200));
        eprintln!(
            "{settings:?}: 300 rows in {short_count} strips (tallest {short_tallest}), 1200 in {tall_count} (tallest {tall_tallest})"
        );
        assert_eq!(short_tallest, tall_tallest, "the tallest strip grew with the image");
        assert!(tall_count >= 4 * short_count - 1, "four times the rows should come in about four times the strips");
    }
}

#[test]
fn files_written_while_rendering_are_the_bytes_of_the_whole_films_writers() {
    let dir = scratch();
    let scene = repo("scenes/course/scene4_14_faceted_gem.txt");
    let jobs = dir.path().join("jobs.toml");
    let job = |name: &str, exr: &str, extra: &str| {
        format!(
            "[[job]]\nname = \"{name}\"\nscene = {:?}\nsize = [41, 157]\nshadows = true\nbounces = 3\npasses = \"all\"\n\
             exr = {exr}\nldr = [\"{{name}}.tga\", \"{{name}}.png\"]\n\
             passes_ldr = [\"N\", \"Z\", \"shadow\", \"P\", \"crypto_object\", {{ pass = \"P\", path = \"{{name}}.P.tga\" }}, \
             {{ pass = \"direct\", path = \"{{name}}.direct.tga\" }}]\n\
             depth = {{ near = 2, far = 30 }}\n{extra}\n",
            scene.display().to_string()
        )
    };
    let text = [
        job("one", "\"{name}.exr\"", ""),
        job("tent", "\"{name}.exr\"", "samples = 4\nsampler = \"jittered\"\nfilter = { kind = \"tent\", radius = 1.5 }"),
        job(
            "float",
            "{ path = \"{name}.exr\", float = true, multipart = true }",
            "samples = 3\nsampler = \"random\"\nfilter = { kind = \"gaussian\", sigma = 0.7 }\ntonemap = { operator = \"aces\", transfer = \"srgb\" }"),
    ]
    .concat();
    std::fs::write(&jobs, text).unwrap();
    let rendered: Vec<_> = ["1", "2"]
        .iter()
        .map(|threads| {
            let out = dir.path().join(format!("threads{threads}"));
            raytracer_ok(
                dir.path(),
                &["render", "jobs.toml", "--threads", threads, "--out-dir", out.to_str().unwrap()],
            );
            out
        })
        .collect();
    // The whole-film writers, on the whole-film render.
    let reference = dir.path().join("whole");
    let options = raytracer::job::load::LoadOptions { out_dir: Some(reference.clone()), overrides: Vec::new() };
    std::fs::create_dir_all(&reference).unwrap();
    for job in raytracer::job::load::load(&jobs, &options).unwrap().jobs {
        let (desc, world) = job.load().unwrap();
        let (film, _) = render_unstreamed(&world, &job.settings, (job.width, job.height), 0..job.height, job.passes());
        job.write(&film, &desc).unwrap();
    }
    let mut names: Vec<_> = std::fs::read_dir(&reference).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert_eq!(names.len(), 3 * 10, "{names:?}");
    for name in &names {
        let want = std::fs::read(reference.join(name)).unwrap();
        for out in &rendered {
            let got = std::fs::read(out.join(name)).unwrap();
            assert!(got == want, "{}: {} differs from the whole film's file", out.display(), name.to_string_lossy());
        }
    }
    eprintln!("{} files streamed, each the whole film's bytes at 1 and 2 threads", names.len());
}

/// A job's writer completes its files as soon as it is told that every strip has been
/// sent ([`Writer::close`]), before anyone waits for it: a batch relies on this to
/// complete each job's files (their last rows, `fsync` and rename) while the next
/// jobs render. Until then the rows are in but the file is not in place.
#[test]
fn a_closed_writer_completes_its_files_before_it_is_waited_for() {
    use raytracer::output::PreviewMapping;
    use raytracer::output::stream::{LdrTarget, Outputs, Writer};
    use std::time::{Duration, Instant};
    let dir = scratch();
    let path = dir.path().join("beauty.tga");
    let passes: PassSet = [Aov::Beauty].into_iter().collect();
    let target =
        LdrTarget { path: path.clone(), aov: Aov::Beauty, mapping: PreviewMapping::Tonemap(Default::default()) };
    let mut writer = Writer::spawn(Outputs::open((5, 6), passes, None, &[target]).unwrap());
    for first_row in [0, 3] {
        let mut film = Film::new(5, 3, passes);
        film.planes.iter_mut().for_each(|p| p.data.fill(0.25 + first_row as f32 / 10.0));
        writer.send(Strip { first_row, film }).unwrap();
    }
    // Every row is queued, but the writer cannot know that no more will come.
    std::thread::sleep(Duration::from_millis(50));
    assert!(!writer.is_finished() && !path.exists(), "the file was completed before the writer was closed");
    writer.close();
    let start = Instant::now();
    while !writer.is_finished() {
        assert!(start.elapsed() < Duration::from_secs(60), "the closed writer did not complete its file");
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(path.exists(), "the TGA is in place before `wait` is called");
    writer.wait().unwrap();
    let image = imgtool::load(&path).unwrap();
    assert_eq!((image.width, image.height), (5, 6));
    eprintln!("completed {:?} after close, before wait", start.elapsed());
}
