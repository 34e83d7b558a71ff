//! The BVH against brute force: random rays through the course's bunnies must find the
//! same nearest distance (bit for bit) and the same occlusion as testing every triangle
//! with the scalar watertight test; and against a linear scan over the same slots, the
//! same triangle too.

use crate::harness::*;
use glam::{Affine3A, Vec3, Vec3A};
use raytracer::accel::{CACHED_MAX_TRIANGLES, Triangles};
use raytracer::commands::bench::mesh::{self, MeshKind};
use raytracer::commands::bench::{make, trace};
use raytracer::geometry::{Ray, RayPre, Triangle};

/// Nearest distance over every triangle, scalar, strict `<` (the first of equals wins).
fn brute_force(triangles: &[Triangle], ray: &Ray) -> Option<(f32, usize)> {
    let pre = RayPre::new(ray);
    let mut best: Option<(f32, usize)> = None;
    for (i, tri) in triangles.iter().enumerate() {
        let t_max = best.map_or(f32::INFINITY, |b| b.0);
        if let Some(hit) = tri.intersect(ray, &pre, 0.0, t_max) {
            best = Some((hit.t, i));
        }
    }
    best
}

/// [`check_triangles`] on a course mesh whose tree prefetches (`prefetches`) or not
/// (`accel::UNPREFETCHED_MAX_BYTES`): the tests cover both traversals.
fn check_mesh(name: &str, rays: usize, prefetches: bool) {
    let triangles = trace::load_triangles(&repo(&format!("scenes/course/{name}"))).unwrap();
    let set = Triangles::new(&triangles).unwrap();
    assert_eq!(set.prefetches(), prefetches, "{name}: {} node bytes", set.stats().map_or(0, |s| s.bytes));
    check_triangles(name, &triangles, rays);
}

fn check_triangles(name: &str, triangles: &[Triangle], rays: usize) {
    let sphere = make::bounding_sphere(triangles);
    let mut all = make::random(sphere, rays, 11);
    // Primary-style rays from outside too: a coarse grid of the benchmark camera.
    all.extend(make::primary(sphere).into_iter().step_by(997).take(rays));
    check_rays(name, triangles, &all);
}

/// [`check_triangles`] on the rays `all`, of which more than a twentieth must hit.
fn check_rays(name: &str, triangles: &[Triangle], all: &[Ray]) {
    let set = Triangles::new(triangles).unwrap();
    assert!(set.has_bvh());
    let rays = all.len() / 2;
    let (mut hits, mut blocked) = (0, 0);
    // Carried from ray to ray, as a render's worker carries a light's hint.
    let (mut hint, mut short_hint) = (u32::MAX, u32::MAX);
    for (i, ray) in all.iter().enumerate() {
        let expected = brute_force(triangles, ray);
        let found = set.closest(ray, 0.0, f32::INFINITY);
        assert_eq!(
            expected.map(|e| e.0.to_bits()),
            found.map(|f| f.hit.t.to_bits()),
            "{name}: ray {i} {ray:?}: brute force {expected:?}, BVH {found:?}"
        );
        if let (Some((t, index)), Some(f)) = (expected, found) {
            // The same triangle: among equal distances the first in the input wins.
            let source = set.source(f.slot) as usize;
            assert!(source == index && t == f.hit.t, "{name}: ray {i}: triangle {source} instead of {index}");
            hits += 1;
        }
        let occluded = set.occluded(ray, 0.0, f32::INFINITY);
        assert_eq!(occluded, expected.is_some(), "{name}: ray {i}: occlusion disagrees");
        blocked += occluded as usize;
        // A shorter interval: occluded exactly when the nearest hit is inside it.
        let t_max = expected.map_or(1.0, |e| e.0 * 0.999);
        let expect_short = expected.is_some_and(|e| e.0 < t_max);
        assert_eq!(set.occluded(ray, 0.0, t_max), expect_short, "{name}: ray {i}: short occlusion");
        // The hinted query answers the same whatever the last ray left; it leaves a
        // block exactly when the ray is blocked.
        for (hint, t_max, expected) in [(&mut hint, f32::INFINITY, occluded), (&mut short_hint, t_max, expect_short)] {
            assert_eq!(set.occluded_hinted(ray, 0.0, t_max, hint), expected, "{name}: ray {i}: hinted occlusion");
            assert_eq!(*hint != u32::MAX, expected, "{name}: ray {i}: hint {hint} left");
        }
    }
    assert!(hits > rays / 10 && blocked == hits, "{name}: only {hits} hits of {}", all.len());
}

/// Rays from `rays`' origins towards `targets`, one each, in order: rays that hit
/// what they aim at, beside random ones that mostly miss.
fn aimed_at(rays: &[Ray], targets: impl Iterator<Item = Vec3A>) -> Vec<Ray> {
    rays.iter().zip(targets).map(|(ray, target)| Ray::new(ray.origin, (target - ray.origin).normalize())).collect()
}

#[test]
fn bvh_matches_brute_force_on_bunny_200() {
    check_mesh("bunny_200.obj", 4000, false);
}

#[test]
fn bvh_matches_brute_force_on_bunny_5k() {
    check_mesh("bunny_5k.obj", 1500, true);
}

/// The benchmark's generated shapes (small versions): soup and slivers stress the
/// build differently from a closed surface. At two sizes, either side of
/// [`CACHED_MAX_TRIANGLES`], so both SAH prices' trees are checked.
#[test]
fn bvh_matches_brute_force_on_generated_meshes() {
    let bunny = trace::load_triangles(&repo("scenes/course/bunny_200.obj")).unwrap();
    for size in [12_000, CACHED_MAX_TRIANGLES + 4000] {
        for kind in [MeshKind::Heightfield, MeshKind::Subdivided, MeshKind::Soup, MeshKind::Thin] {
            let mesh = mesh::generate(kind, size, 2, Some(&bunny)).unwrap();
            let triangles = trace::f32_triangles(&mesh.vertices, &mesh.triangles);
            let priced_as_cached = triangles.len() <= CACHED_MAX_TRIANGLES;
            assert_eq!(priced_as_cached, size < CACHED_MAX_TRIANGLES, "{kind:?}: {} triangles", triangles.len());
            check_triangles(&format!("{kind:?} {}", triangles.len()), &triangles, 400);
        }
    }
}

/// Small meshes whose triangles lie across their boxes are built over pieces of them
/// (`accel::SPLIT_MAX_TRIANGLES`): the course's transparent bars (three rotated boxes)
/// and its gem. The same hits as brute force, nearest triangle included.
#[test]
fn bvh_over_cut_triangles_matches_brute_force() {
    let cube = trace::load_triangles(&repo("scenes/course/cube.obj")).unwrap();
    // scene4_06_transparentBars.txt's three bars, in its order of transforms.
    let bars: Vec<Triangle> = [(60.0f32, 1.0f32), (-60.0, 0.0), (180.0, -1.0)]
        .into_iter()
        .flat_map(|(z_degrees, z)| {
            let to_world = Affine3A::from_rotation_x(90f32.to_radians())
                * Affine3A::from_rotation_z(z_degrees.to_radians())
                * Affine3A::from_translation(Vec3::new(0.0, 0.0, z))
                * Affine3A::from_scale(Vec3::new(2.2, 0.5, 0.35));
            cube.iter().map(move |t| Triangle { v: t.v.map(|v| to_world.transform_point3a(v)) })
        })
        .collect();
    let gem = trace::load_triangles(&repo("scenes/course/diamond.obj")).unwrap();
    for (name, triangles) in [("bars", bars), ("gem", gem)] {
        assert!(Triangles::new(&triangles).unwrap().is_cut(), "{name}: the SAH kept whole triangles");
        check_triangles(name, &triangles, 3000);
        // Rays from inside, as the refracted rays of these scenes are.
        let sphere = make::bounding_sphere(&triangles);
        let centre = triangles.iter().map(|t| (t.v[0] + t.v[1] + t.v[2]) / 3.0).sum::<Vec3A>() / triangles.len() as f32;
        let inside: Vec<Ray> = make::random(sphere, 2000, 5)
            .iter()
            .map(|r| Ray::new(centre + (r.origin - centre) * 1e-3, r.dir))
            .collect();
        check_rays(&format!("{name} from inside"), &triangles, &inside);
    }
}

#[test]
fn bvh_matches_brute_force_on_a_tree_deeper_than_the_shallow_stack() {
    // Triangles whose boxes nest (each holds the one before): the SAH peels off one
    // triangle a level, so the tree is deep for its size, and traversal takes the
    // stack of deep trees (an `ArrayVec`) rather than the zeroed array of shallow ones.
    let triangles: Vec<Triangle> = (0..3000)
        .map(|i| {
            let s = 1.001f32.powi(i);
            // Nearly flat, facing the benchmark camera (on +z), each tilted a little more.
            let (low, high) = (-0.01 * s, 0.01 * s * (1.0 + 0.001 * i as f32));
            Triangle { v: [Vec3A::new(-s, -s, low), Vec3A::new(s, -s, high), Vec3A::new(0.0, s, low)] }
        })
        .collect();
    let depth = Triangles::new(&triangles).unwrap().stats().unwrap().depth;
    assert!(depth >= 10, "the tree is only {depth} levels deep: it tests the shallow stack");
    // Random rays, and as many aimed at a triangle's centre from a random point.
    let sphere = make::bounding_sphere(&triangles);
    let mut rays = make::random(sphere, 400, 5);
    let centres = (0..).map(|k| triangles[k * 7919 % triangles.len()].v.iter().sum::<Vec3A>() / 3.0);
    rays.extend(aimed_at(&rays, centres));
    check_rays("nested", &triangles, &rays);
}

/// `bench make-mesh`, `make-rays` and `rays --both --json` from the command line: every
/// closest hit at an unbounded distance is also an any-hit.
#[test]
fn bench_commands_generate_and_trace_a_mesh() {
    let dir = scratch();
    let stdout = |args: &[&str]| {
        let out = raytracer(dir.path(), args);
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let out = stdout(&["bench", "make-mesh", "--kind", "thin", "--triangles", "5000", "-o", "m.obj"]);
    assert!(out.contains("5000 triangles"), "{out}");
    stdout(&["bench", "make-rays", "--mesh", "m.obj", "--kind", "random", "--n", "2000", "-o", "r.bin"]);
    let out = stdout(&["bench", "rays", "--mesh", "m.obj", "--rays", "r.bin", "--both", "--passes", "1", "--json"]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2, "{out}");
    let hits = |line: &str| line.split("\"hits\":").nth(1).and_then(|h| h.split(',').next()).map(str::to_string);
    assert!(lines[0].contains("\"query\":\"closest\"") && lines[1].contains("\"query\":\"occluded\""));
    assert_eq!(hits(lines[0]), hits(lines[1]));
    assert!(hits(lines[0]).is_some_and(|h| h.parse::<u32>().is_ok_and(|h| h > 100)), "{out}");
}

#[test]
fn bvh_matches_a_linear_scan_of_its_own_slots() {
    // The tie rule (nearest, then first in the input) makes the triangle itself
    // independent of the traversal and of the build: scanning the slots finds it too
    // (in a cut mesh a triangle may have several slots, so compared by input index).
    let triangles = trace::load_triangles(&repo("scenes/course/bunny_1k.obj")).unwrap();
    let sphere = make::bounding_sphere(&triangles);
    let set = Triangles::new(&triangles).unwrap();
    let slots: Vec<(u32, Triangle)> =
        (0..set.slots() as u32).filter(|&s| set.source(s) != u32::MAX).map(|s| (s, set.triangle(s))).collect();
    for ray in make::random(sphere, 3000, 5) {
        let pre = RayPre::new(&ray);
        let mut best: Option<(f32, u32)> = None;
        for (slot, tri) in &slots {
            let Some(hit) = tri.intersect(&ray, &pre, 0.0, f32::INFINITY) else { continue };
            let first = |b: (f32, u32)| hit.t < b.0 || (hit.t == b.0 && set.source(*slot) < set.source(b.1));
            if best.is_none_or(first) {
                best = Some((hit.t, *slot));
            }
        }
        let found = set.closest(&ray, 0.0, f32::INFINITY).map(|f| (f.hit.t, set.source(f.slot)));
        assert_eq!(best.map(|(t, slot)| (t, set.source(slot))), found, "{ray:?}");
    }
}

/// Rays traced in packets find the same hits, bit for bit (distance, barycentrics,
/// triangle), and the same occlusion as one by one: camera row strips and 4 × 4 camera
/// tiles (as renders trace them), rays from one
/// origin in a cone (a light's shadow rays reversed), rays from spread origins towards
/// one point (shadow rays to a light), mixed random rays (no common signs: traced one by
/// one inside), and intervals cut short.
#[test]
fn packets_match_single_rays_bit_for_bit() {
    use raytracer::accel::PACKET;
    use raytracer::accel::TriangleSlotHit;
    let triangles = trace::load_triangles(&repo("scenes/course/bunny_5k.obj")).unwrap();
    let sphere = make::bounding_sphere(&triangles);
    let set = Triangles::new(&triangles).unwrap();
    let primary: Vec<Ray> = make::primary(sphere).into_iter().skip(400_000).take(40_000).collect();
    let tiles = trace::in_tiles(&primary, make::PRIMARY_SIZE as usize).unwrap();
    let random = make::random(sphere, 8000, 3);
    let light = glam::Vec3A::new(0.3, 2.0, 1.0) * sphere.1 as f32 + sphere.0.as_vec3a();
    let to_light: Vec<Ray> = random.iter().map(|r| Ray::new(r.origin, (light - r.origin).normalize())).collect();
    let from_light: Vec<Ray> = random.iter().map(|r| Ray::new(light, (r.origin - light).normalize())).collect();
    let mut packets_traced = 0;
    for (name, rays) in [
        ("primary", &primary),
        ("tiles", &tiles),
        ("random", &random),
        ("to light", &to_light),
        ("from light", &from_light),
    ] {
        for (p, packet) in rays.chunks(PACKET).enumerate() {
            for t_max in [f32::INFINITY, sphere.1 as f32 * 2.0] {
                let mut found: [Option<TriangleSlotHit>; PACKET] = [None; PACKET];
                set.closest_packet(packet, 0.0, t_max, &mut found);
                let mut blocked = [false; PACKET];
                set.occluded_packet(packet, 0.0, t_max, &mut blocked);
                for (i, ray) in packet.iter().enumerate() {
                    let single = set.closest(ray, 0.0, t_max);
                    let bits = |h: Option<TriangleSlotHit>| {
                        h.map(|h| (h.hit.t.to_bits(), h.hit.b1.to_bits(), h.hit.b2.to_bits(), h.slot))
                    };
                    assert_eq!(bits(found[i]), bits(single), "{name}: packet {p}, ray {i}, t_max {t_max}");
                    assert_eq!(blocked[i], set.occluded(ray, 0.0, t_max), "{name}: packet {p}, ray {i}, occlusion");
                }
                packets_traced += 1;
            }
        }
    }
    assert!(packets_traced > 2000);
    // The primary strips did hit the bunny, so the packet path was exercised with hits.
    let mut found = [None; PACKET];
    let hits: usize = primary
        .chunks(PACKET)
        .map(|packet| {
            set.closest_packet(packet, 0.0, f32::INFINITY, &mut found);
            found[..packet.len()].iter().flatten().count()
        })
        .sum();
    assert!(hits > 5000, "{hits} primary hits");
}

/// The benchmark's tiles are the renders' camera tiles (both walk `render::band_tiles`):
/// every ray once, tile by tile from the top left, each tile's pixels row by row, edge
/// tiles cut to the image.
#[test]
fn ray_files_reorder_into_camera_tiles() {
    use raytracer::render::CAMERA_TILE;
    let (width, height) = (6usize, 5usize);
    // Each ray's origin says which pixel it is.
    let rays: Vec<Ray> = (0..width * height)
        .map(|i| Ray::new(glam::Vec3A::new((i % width) as f32, (i / width) as f32, 0.0), glam::Vec3A::Z))
        .collect();
    let tiled = trace::in_tiles(&rays, width).unwrap();
    let pixels: Vec<(u32, u32)> = tiled.iter().map(|r| (r.origin.x as u32, r.origin.y as u32)).collect();
    let [columns, rows] = CAMERA_TILE;
    assert_eq!((columns, rows), (4, 4));
    let mut expected = Vec::new();
    for (left, top) in [(0, 0), (4, 0), (0, 4), (4, 4)] {
        for y in top..(top + rows).min(height as u32) {
            for x in left..(left + columns).min(width as u32) {
                expected.push((x, y));
            }
        }
    }
    assert_eq!(pixels, expected);
    assert_eq!(&pixels[..4], &[(0, 0), (1, 0), (2, 0), (3, 0)]);
    assert_eq!(pixels[4], (0, 1), "the first packet is the top-left 4 × 4 tile");
    assert!(trace::in_tiles(&rays, 7).is_none(), "30 rays are not whole rows of 7");
}

/// Camera rays traced as packets through a whole world (triangles as a packet,
/// spheres and planes ray by ray) get `World::intersect`'s answer, bit for bit, on
/// every course scene (orthographic and perspective cameras, meshes, instanced
/// spheres, planes), in row strips of 16 and in the renders' 4 × 4 tiles, including
/// packets cut short at the image's edges.
#[test]
fn world_packets_match_single_rays_on_every_course_scene() {
    use raytracer::accel::PACKET;
    let (width, height) = (53u32, 21u32);
    let mut checked = 0usize;
    let tile_shapes = [[PACKET as u32, 1], raytracer::render::CAMERA_TILE];
    for scene in course_scenes() {
        let desc = raytracer::scene::load(&scene).unwrap_or_else(|e| panic!("{e}"));
        let world = raytracer::world::World::build(&desc, width, height).unwrap();
        for [columns, rows] in tile_shapes {
            for (top, left) in (0..height)
                .step_by(rows as usize)
                .flat_map(|y| (0..width).step_by(columns as usize).map(move |x| (y, x)))
            {
                let (rays, t_min): (Vec<Ray>, Vec<f32>) = (top..(top + rows).min(height))
                    .flat_map(|y| (left..(left + columns).min(width)).map(move |x| (x, y)))
                    .map(|(x, y)| {
                        world.camera.generate((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32)
                    })
                    .unzip();
                assert!(rays.len() <= PACKET);
                let mut packet = vec![None; rays.len()];
                world.intersect_packet(&rays, t_min[0], f32::INFINITY, &mut packet);
                for (ray, got) in rays.iter().zip(&packet) {
                    let want = world.intersect(ray, t_min[0], f32::INFINITY);
                    let bits = |h: &Option<raytracer::world::SurfaceHit>| {
                        h.map(|h| {
                            (
                                h.t.to_bits(),
                                h.point.to_array().map(f32::to_bits),
                                h.normal.to_array().map(f32::to_bits),
                                h.object,
                            )
                        })
                    };
                    assert_eq!(bits(got), bits(&want), "{}: tile {columns}×{rows} at ({left}, {top})", scene.display());
                    checked += usize::from(want.is_some());
                }
            }
        }
    }
    println!("{checked} camera-ray hits of {} scenes the same through packets", course_scenes().len());
    assert!(checked > 10_000);
}

/// Spheres, scanned (up to six) or in a tree, find what testing every one finds: the
/// nearest distance, then the first in the input (copies of a sphere tie), and the
/// same occlusion, whole and cut short.
#[test]
fn shapes_match_brute_force_with_and_without_a_tree() {
    use glam::DVec3;
    use raytracer::accel::{Shape, Shapes};
    use raytracer::geometry::Sphere;
    for count in [5, 300] {
        // Centres in the unit ball and radii from the benchmark's seeded random rays
        // (an origin each, and a direction component for the radius).
        let mut shapes = Vec::new();
        for seed_ray in make::random((DVec3::ZERO, 1.0), count, 3) {
            let sphere = Shape::Sphere(Sphere { center: seed_ray.origin, radius: 0.05 + 0.2 * seed_ray.dir.x.abs() });
            shapes.push(sphere);
            if shapes.len() % 4 == 0 {
                shapes.push(sphere);
            }
            if shapes.len() >= count {
                break;
            }
        }
        let set = Shapes::new(&shapes).unwrap();
        assert_eq!(set.has_bvh(), count > 6, "{count} spheres");
        let (mut hits, mut ties) = (0, 0);
        // Random rays, and as many from the same origins aimed at a sphere's centre.
        let mut rays = make::random((DVec3::ZERO, 2.0), 1500, 7);
        let centres: Vec<Vec3A> =
            shapes.iter().filter_map(|s| if let Shape::Sphere(s) = s { Some(s.center) } else { None }).collect();
        rays.extend(aimed_at(&rays, centres.iter().copied().cycle()));
        for (i, ray) in rays.iter().enumerate() {
            let all: Vec<Option<f32>> = shapes.iter().map(|s| s.intersect(ray, 0.0, f32::INFINITY)).collect();
            let nearest = all.iter().flatten().copied().reduce(f32::min);
            let expected = nearest.and_then(|t| all.iter().position(|&a| a == Some(t)).map(|index| (t, index)));
            let found = set.closest(ray, 0.0, f32::INFINITY).map(|(t, slot)| (t, set.source(slot) as usize));
            assert_eq!(found, expected, "{count} spheres, ray {i}");
            ties += usize::from(nearest.is_some_and(|t| all.iter().filter(|&&a| a == Some(t)).count() > 1));
            hits += usize::from(expected.is_some());
            assert_eq!(set.occluded(ray, 0.0, f32::INFINITY), expected.is_some(), "{count} spheres, ray {i}");
            let short = nearest.map_or(1.0, |t| t * 0.999);
            assert_eq!(set.occluded(ray, 0.0, short), nearest.is_some_and(|t| t < short), "{count} spheres, ray {i}");
        }
        assert!(hits > 300 && ties > 30, "{count} spheres: {hits} hits, {ties} ties of 3000 rays");
    }
}
