//! A bounce sweep from one trace (`render_shared_bounces`): each limit's film and ray
//! count are those of a render of its own with that many bounces, bit for bit, on
//! scenes that reflect, refract (inside closed meshes and spheres) and shadow, with
//! every pass, limits in any order and repeated, on one thread and on two, one centre
//! sample per pixel and antialiased (jittered samples through tent and Gaussian
//! filters, whose sums cross bands).

use crate::harness::*;
use raytracer::aov::PassSet;
use raytracer::film::Film;
use raytracer::filter::Filter;
use raytracer::render::{can_share_bounces, render, render_shared_bounces};
use raytracer::sampler::SamplerKind;
use raytracer::settings::RenderSettings;
use raytracer::world::World;

fn bits(film: &Film) -> Vec<Vec<u32>> {
    film.planes.iter().map(|p| p.data.iter().map(|v| v.to_bits()).collect()).collect()
}

fn whitted(bounces: u32) -> RenderSettings {
    RenderSettings { shadows: true, shade_back: true, bounces, weight: 0.01, ..RenderSettings::default() }
}

fn world(scene: &str, size: u32) -> World {
    let desc = raytracer::scene::load(&repo(&format!("scenes/course/{scene}"))).unwrap();
    World::build(&desc, size, size).unwrap()
}

/// Every limit of `limits` from one trace against its own render, on `threads` threads.
fn check(scene: &str, limits: &[u32], threads: usize) {
    check_with(scene, limits, threads, RenderSettings::default(), 48);
}

/// [`check`] with the sampling of `sampling` (its samples, sampler and filter).
fn check_with(scene: &str, limits: &[u32], threads: usize, sampling: RenderSettings, size: u32) {
    let settings = |bounces: u32| RenderSettings {
        samples: sampling.samples,
        sampler: sampling.sampler,
        filter: sampling.filter,
        ..whitted(bounces)
    };
    let world = world(scene, size);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let shared = pool
        .install(|| render_shared_bounces(&world, &settings(99), (size, size), PassSet::all(), limits, &|_| {}))
        .expect("fixed-count settings share a trace");
    assert_eq!(shared.len(), limits.len());
    for (&limit, (film, stats)) in limits.iter().zip(&shared) {
        let (own, own_stats) = render(&world, &settings(limit), size, size, PassSet::all(), &|_| {});
        assert!(bits(film) == bits(&own), "{scene}: bounces {limit} from the shared trace differ from its own render");
        assert_eq!((stats.rays, stats.non_finite), (own_stats.rays, own_stats.non_finite), "{scene}: bounces {limit}");
        println!("{scene}, {threads} thread(s): bounces {limit} identical, {} rays", stats.rays);
    }
}

#[test]
fn each_limit_of_a_shared_trace_is_its_own_render_bit_for_bit() {
    for scene in [
        "scene4_04_reflective_sphere.txt",
        "scene4_06_transparentBars.txt",
        "scene4_09_transparent_sphere_2.0.txt",
        "scene4_14_faceted_gem.txt",
    ] {
        check(scene, &[0, 1, 2, 3, 4, 5], 1);
        check(scene, &[3, 0, 5, 1, 1], 2);
    }
    // One limit, and limits beyond what the scene's weights let rays reach.
    check("scene4_03_mirrored_floor.txt", &[1], 2);
    check("scene4_07_transparent_sphere_1.0.txt", &[9, 40, 2, 0, 7, 6, 8, 1], 2);
}

#[test]
fn antialiased_limits_of_a_shared_trace_are_their_own_renders_bit_for_bit() {
    let jittered = |filter| RenderSettings { samples: 4, sampler: SamplerKind::Jittered, filter, ..Default::default() };
    // A tent of radius 1.5 and a Gaussian reach rows of the bands above and below.
    let (tent, gaussian) = (Filter::Tent { radius: 1.5 }, Filter::Gaussian { sigma: 0.7 });
    check_with("scene4_14_faceted_gem.txt", &[0, 1, 2, 5], 2, jittered(tent), 40);
    check_with("scene4_06_transparentBars.txt", &[3, 0, 1], 1, jittered(gaussian), 40);
    let random = RenderSettings { samples: 3, sampler: SamplerKind::Random, ..Default::default() };
    check_with("scene4_09_transparent_sphere_2.0.txt", &[2, 4], 2, random, 40);
}

#[test]
fn only_fixed_count_renders_of_one_to_eight_limits_share_a_trace() {
    let world = world("scene4_04_reflective_sphere.txt", 16);
    let shared = |settings: RenderSettings, limits: &[u32]| {
        render_shared_bounces(&world, &settings, (16, 16), PassSet::all(), limits, &|_| {}).is_some()
    };
    assert!(shared(whitted(1), &[1, 2]));
    assert!(!shared(whitted(1), &[]), "no limit, no trace");
    assert!(!shared(whitted(1), &[0; 9]), "more limits than one trace serves");
    let antialiased = RenderSettings { samples: 4, ..whitted(1) };
    assert!(can_share_bounces(&antialiased) && shared(antialiased, &[1, 2]));
    assert!(can_share_bounces(&whitted(3)));
    use raytracer::settings::{Adaptive, Target};
    let adaptive = Adaptive { min: 4, max: 16, threshold: Some(0.01), target: Target::default(), flat_stop: false };
    let adaptive = RenderSettings { adaptive: Some(adaptive), ..whitted(1) };
    assert!(!can_share_bounces(&adaptive) && !shared(adaptive, &[1, 2]), "adaptive samples follow each image");
}
