//! `Triangles` without a tree, and the tie rule with one.

use super::*;
use glam::Vec3A;

#[test]
fn empty_and_tiny_sets_answer_without_a_tree() {
    let ray = Ray::new(Vec3A::new(0.25, 0.25, 1.0), -Vec3A::Z);
    let empty = Triangles::new(&[]).unwrap();
    assert!(empty.is_empty() && empty.closest(&ray, 0.0, f32::INFINITY).is_none());
    assert!(!empty.occluded(&ray, 0.0, f32::INFINITY));
    let tri = Triangle { v: [Vec3A::ZERO, Vec3A::X, Vec3A::Y] };
    let one = Triangles::new(&[tri]).unwrap();
    assert!(!one.has_bvh());
    let hit = one.closest(&ray, 0.0, f32::INFINITY).unwrap();
    assert_eq!((hit.hit.t, one.source(hit.slot)), (1.0, 0));
    assert!(one.occluded(&ray, 0.0, 2.0) && !one.occluded(&ray, 0.0, 0.5));
}

#[test]
fn equal_distances_go_to_the_first_input_triangle() {
    // A stack of identical triangles: every one is hit at the same distance.
    let tri = Triangle { v: [Vec3A::ZERO, Vec3A::X, Vec3A::Y] };
    let set = Triangles::new(&vec![tri; 100]).unwrap();
    assert!(set.has_bvh());
    let ray = Ray::new(Vec3A::new(0.25, 0.25, 1.0), -Vec3A::Z);
    assert_eq!(set.closest(&ray, 0.0, f32::INFINITY).map(|h| set.source(h.slot)), Some(0));
}
