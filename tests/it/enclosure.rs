//! The closed-surface shadow shortcut (`raytracer::world::enclosure`): shadow rays that leave
//! a closed surface into the volume it bounds are counted as blocked without being
//! traced; and the clear-side shortcut (`raytracer::world::clear`): rays that leave a
//! triangle into a side no triangle reaches skip the triangles. These tests hold both
//! to the traced answer, bit for bit, on every pass.

use crate::harness::*;
use crate::stress::{course_settings, moved, parse};
use glam::DVec3;
use raytracer::aov::PassSet;
use raytracer::film::Film;
use raytracer::render::{RenderStats, render};
use raytracer::scene::SceneDesc;
use raytracer::world::World;

const SIZE: u32 = 100;

/// Renders `desc` with the shortcuts and with every ray traced against everything.
fn both_ways(desc: &SceneDesc) -> (World, (Film, RenderStats), (Film, RenderStats)) {
    let world = World::build(desc, SIZE, SIZE).unwrap_or_else(|e| panic!("{e}"));
    let settings = course_settings(5);
    let shortcut = render(&world, &settings, SIZE, SIZE, PassSet::all(), &|_| {});
    let traced = world.clone().without_shortcuts();
    let traced = render(&traced, &settings, SIZE, SIZE, PassSet::all(), &|_| {});
    (world, shortcut, traced)
}

/// Pixels where any pass differs in any bit.
fn differing_pixels(a: &Film, b: &Film) -> usize {
    let pixels = (a.width * a.height) as usize;
    (0..pixels)
        .filter(|&i| {
            a.planes.iter().zip(&b.planes).any(|(pa, pb)| {
                let n = pa.data.len() / pixels;
                pa.data[i * n..(i + 1) * n]
                    .iter()
                    .zip(&pb.data[i * n..(i + 1) * n])
                    .any(|(x, y)| x.to_bits() != y.to_bits())
            })
        })
        .count()
}

#[test]
fn every_course_scene_renders_the_same_bits_with_the_shortcut_and_traces_fewer_rays() {
    let (mut saved, mut total) = (0u64, 0u64);
    for path in course_scenes() {
        let desc = raytracer::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let (world, (fast, fast_stats), (slow, slow_stats)) = both_ways(&desc);
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let differing = differing_pixels(&fast, &slow);
        println!(
            "{name:45} {:6} enclosing primitives, rays {:8} → {:8} ({:4.1} % fewer), {differing} pixels differ",
            world.enclosing_primitive_count(),
            slow_stats.rays,
            fast_stats.rays,
            100.0 * (slow_stats.rays - fast_stats.rays) as f64 / slow_stats.rays as f64
        );
        assert_eq!(differing, 0, "{name}: the shortcut changed {differing} pixels");
        assert!(fast_stats.rays <= slow_stats.rays);
        saved += slow_stats.rays - fast_stats.rays;
        total += slow_stats.rays;
    }
    println!("all course scenes: {saved} of {total} rays saved");
    assert!(saved > 0);
}

#[test]
fn every_stress_scene_renders_the_same_bits_with_the_shortcut() {
    // The extremes: a gem 10⁶ units out, IOR 10⁻³ and 10³, total internal reflection,
    // grazing planes, rays through mesh edges and vertices, colours above 1.
    let mut scenes: Vec<_> = std::fs::read_dir(repo("scenes/stress"))
        .expect("scenes/stress")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 10, "{scenes:?}");
    for path in scenes {
        let desc = raytracer::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let (world, (fast, fast_stats), (slow, slow_stats)) = both_ways(&desc);
        let differing = differing_pixels(&fast, &slow);
        println!(
            "{}: {} enclosing primitives, rays {} → {}, {differing} pixels differ",
            path.display(),
            world.enclosing_primitive_count(),
            slow_stats.rays,
            fast_stats.rays
        );
        assert_eq!(differing, 0, "{}", path.display());
        // Tiny and far: offsets and winding numbers at other magnitudes.
        for (scale, offset) in [(1e-4, DVec3::ZERO), (1.0, DVec3::splat(1e6)), (1e4, DVec3::splat(-3e5))] {
            let (_, (fast, _), (slow, _)) = both_ways(&moved(&desc, scale, offset));
            let differing = differing_pixels(&fast, &slow);
            assert_eq!(differing, 0, "{} scaled {scale} moved {offset}", path.display());
        }
    }
}

#[test]
fn the_gem_and_the_bars_are_closed_and_trace_a_fifth_fewer_rays() {
    for (name, triangles) in [("scene4_14_faceted_gem.txt", 110), ("scene4_06_transparent_bars.txt", 36)] {
        let desc = raytracer::scene::load(&repo(&format!("scenes/course/{name}"))).unwrap_or_else(|e| panic!("{e}"));
        let (world, (_, fast), (_, slow)) = both_ways(&desc);
        assert_eq!(world.enclosing_primitive_count(), triangles, "{name}");
        println!("{name}: {} clear-sided triangles", world.clear_triangle_count());
        let fewer = 1.0 - fast.rays as f64 / slow.rays as f64;
        println!("{name}: {:.1} % fewer rays", 100.0 * fewer);
        assert!(fewer > 0.2, "{name}: only {:.1} % fewer rays", 100.0 * fewer);
    }
}

/// A glass ball and a glass cube (its mesh seen through a mirroring scale) in front of
/// a wall, lit by `lights`.
fn glass_scene(lights: &str, count: usize) -> SceneDesc {
    parse(&format!(
        "PerspectiveCamera {{ center 0 0 6 direction 0 0 -1 up 0 1 0 angle 40 }}
         Lights {{ numLights {count} {lights} }}
         Background {{ color 0.1 0.1 0.2 ambientLight 0.1 0.1 0.1 }}
         Materials {{ numMaterials 2
             PhongMaterial {{ diffuseColor 0.8 0.8 0.8 }}
             PhongMaterial {{ diffuseColor 0.2 0.2 0.2 specularColor 0.5 0.5 0.5 exponent 20
                 reflectiveColor 0.2 0.2 0.2 transparentColor 0.8 0.8 0.8 indexOfRefraction 1.5 }} }}
         Group {{ numObjects 3
             MaterialIndex 0 Plane {{ normal 0 0 1 offset -3 }}
             MaterialIndex 1 Sphere {{ center -1.2 0 0 radius 1 }}
             Transform {{ Translate 1.2 0 0 Scale -1 1 1 YRotate 30
                 TriangleMesh {{ obj_file ../course/cube.obj }} }} }}"
    ))
}

#[test]
fn a_light_inside_a_closed_surface_turns_the_shortcut_off_for_that_surface_only() {
    let outside = "PointLight { position 0 4 4 color 0.9 0.9 0.9 attenuation 1 0 0 }";
    let in_ball = "PointLight { position -1.2 0.3 0 color 0.9 0.9 0.9 attenuation 1 0 0 }";
    let in_cube = "PointLight { position 1.2 -0.1 0.1 color 0.9 0.9 0.9 attenuation 1 0 0 }";
    let sun = "DirectionalLight { direction 0.2 -1 -0.3 color 0.5 0.5 0.5 }";
    for (lights, count, enclosing) in [
        (format!("{outside} {sun}"), 2, 1 + 12),
        (format!("{outside} {in_ball}"), 2, 12),
        (format!("{in_cube} {sun}"), 2, 1),
        (format!("{in_ball} {in_cube}"), 2, 0),
    ] {
        let (world, (fast, fast_stats), (slow, slow_stats)) = both_ways(&glass_scene(&lights, count));
        println!(
            "{lights}: {} enclosing primitives, rays {} → {}",
            world.enclosing_primitive_count(),
            slow_stats.rays,
            fast_stats.rays
        );
        assert_eq!(world.enclosing_primitive_count(), enclosing, "{lights}");
        assert_eq!(differing_pixels(&fast, &slow), 0, "{lights}");
        assert_eq!(enclosing == 0, fast_stats.rays == slow_stats.rays, "{lights}");
    }
}

#[test]
fn open_meshes_and_single_triangles_are_never_taken_for_closed() {
    // The course cube without its last triangle.
    let dir = scratch();
    let cube = std::fs::read_to_string(repo("scenes/course/cube.obj")).expect("cube.obj");
    let lines: Vec<&str> = cube.lines().collect();
    let last_face = lines.iter().rposition(|l| l.starts_with("f ")).expect("a face");
    let open: Vec<&str> = lines.iter().enumerate().filter(|&(i, _)| i != last_face).map(|(_, l)| *l).collect();
    let open_cube = dir.path().join("open_cube.obj");
    std::fs::write(&open_cube, open.join("\n")).expect("write open_cube.obj");
    let desc = parse(&format!(
        "PerspectiveCamera {{ center 0 0 6 direction 0 0 -1 up 0 1 0 angle 40 }}
         Lights {{ numLights 1 DirectionalLight {{ direction 0.2 -1 -0.3 color 0.9 0.9 0.9 }} }}
         Background {{ color 0.1 0.1 0.2 ambientLight 0.1 0.1 0.1 }}
         Materials {{ numMaterials 1 PhongMaterial {{ diffuseColor 0.8 0.8 0.8 transparentColor 0.5 0.5 0.5 }} }}
         Group {{ numObjects 3
             MaterialIndex 0
             TriangleMesh {{ obj_file grid.obj }}
             Triangle {{ vertex0 -1 -1 1 vertex1 1 -1 1 vertex2 0 1 1 }}
             Transform {{ YRotate 30 XRotate 20 TriangleMesh {{ obj_file {} }} }} }}",
        open_cube.display()
    ));
    let (world, (fast, _), (slow, _)) = both_ways(&desc);
    assert_eq!(world.enclosing_primitive_count(), 0);
    assert_eq!(differing_pixels(&fast, &slow), 0);
}

#[test]
fn instances_of_one_mesh_are_judged_one_by_one() {
    // One cube file, three instances; the point light sits inside the middle one only.
    let desc = parse(
        "PerspectiveCamera { center 0 0 8 direction 0 0 -1 up 0 1 0 angle 40 }
         Lights { numLights 2
             PointLight { position 0 0.2 0 color 0.9 0.9 0.9 attenuation 1 0 0 }
             DirectionalLight { direction 0.2 -1 -0.3 color 0.5 0.5 0.5 } }
         Background { color 0.1 0.1 0.2 ambientLight 0.1 0.1 0.1 }
         Materials { numMaterials 1
             PhongMaterial { diffuseColor 0.2 0.2 0.2 transparentColor 0.8 0.8 0.8 indexOfRefraction 1.3 } }
         Group { numObjects 3
             MaterialIndex 0
             Transform { Translate -2.5 0 0 Scale 0.8 0.8 0.8 TriangleMesh { obj_file ../course/cube.obj } }
             Transform { Scale 0.8 0.8 0.8 TriangleMesh { obj_file ../course/cube.obj } }
             Transform { Translate 2.5 0 0 Scale -0.8 0.8 0.8 TriangleMesh { obj_file ../course/cube.obj } } }",
    );
    let (world, (fast, _), (slow, _)) = both_ways(&desc);
    assert_eq!(world.enclosing_primitive_count(), 2 * 12);
    assert_eq!(differing_pixels(&fast, &slow), 0);
}
