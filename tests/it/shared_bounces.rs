//! A bounce sweep from one trace (`render_shared_bounces`): each limit's film and ray
//! count are those of a render of its own with that many bounces, bit for bit, on
//! scenes that reflect, refract (inside closed meshes and spheres) and shadow, with
//! every pass, limits in any order and repeated, on one thread and on two.

use crate::harness::*;
use raytracer::aov::PassSet;
use raytracer::film::Film;
use raytracer::render::{can_share_bounces, render, render_shared_bounces};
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
    let size = 48;
    let world = world(scene, size);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let shared = pool
        .install(|| render_shared_bounces(&world, &whitted(99), (size, size), PassSet::all(), limits, &|_| {}))
        .expect("one-sample settings share a trace");
    assert_eq!(shared.len(), limits.len());
    for (&limit, (film, stats)) in limits.iter().zip(&shared) {
        let (own, own_stats) = render(&world, &whitted(limit), size, size, PassSet::all(), &|_| {});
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
fn only_one_sample_renders_of_one_to_eight_limits_share_a_trace() {
    let world = world("scene4_04_reflective_sphere.txt", 16);
    let shared = |settings: RenderSettings, limits: &[u32]| {
        render_shared_bounces(&world, &settings, (16, 16), PassSet::all(), limits, &|_| {}).is_some()
    };
    assert!(shared(whitted(1), &[1, 2]));
    assert!(!shared(whitted(1), &[]), "no limit, no trace");
    assert!(!shared(whitted(1), &[0; 9]), "more limits than one trace serves");
    let antialiased = RenderSettings { samples: 4, ..whitted(1) };
    assert!(!can_share_bounces(&antialiased) && !shared(antialiased, &[1, 2]));
    assert!(can_share_bounces(&whitted(3)));
}
