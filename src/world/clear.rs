//! Triangles with no triangle of the world on one side of their plane.
//!
//! A ray that leaves such a triangle into its clear side cannot meet a triangle again,
//! so it is traced against the spheres and planes only. In a scene of one convex-ish
//! object that is most rays leaving it: the course's gem has 94 of its 110 facets clear
//! outside (its 16 others have a neighbour's corner up to 2.6·10⁻⁴ in front of them),
//! so the reflections off it, the refractions out of it and the shadow rays from it
//! skip its tree (the 800² gem: 11.8 % fewer instructions).
//!
//! Exact, not approximate: every corner of every triangle lies behind the plane, or on
//! it within [`TOLERANCE`] of the triangle's size (coplanar neighbours, which rounding
//! leaves a few ulps off), while the ray's origin starts [`crate::geometry::surface_offset`]
//! (2⁻¹⁸ of its size) in front and moves away. A triangle must lie no nearer the
//! origin than half its largest coordinate, so that the offset at any of its points is
//! at least twice the tolerance. The gap left is a dozen ulps of the triangle's
//! coordinates, more than the watertight test's error, so the traversal it replaces
//! would have found nothing either: every course and stress scene renders the same bits
//! with the shortcut and without, moved far and scaled (`tests/it/enclosure.rs`).

use crate::geometry::Triangle;
use glam::{DVec3, Vec3A};
use rayon::prelude::*;

/// Worlds of more triangles are not checked: the test is every triangle against every
/// distinct corner, and a convex mesh this size takes it all the way (a 4 096-triangle
/// ball, every face clear, 2 050 corners: about 40 ms of CPU); in bigger meshes nearly
/// every triangle has something in front of it, and the shortcut rarely pays.
pub const MAX_CHECKED_TRIANGLES: usize = 4096;

/// How far a corner may lie in front of a plane and still count as on it, relative to
/// the triangle's largest coordinate.
const TOLERANCE: f64 = 1.0 / (1 << 20) as f64;

/// For each of `triangles`: +1 if no triangle reaches in front of its plane on the
/// side its normal (the normalised cross product of its edges, as hits report it)
/// points to, −1 if none reaches the other side, 0 if both sides hold some or the
/// triangle is not checked.
pub fn clear_sides(triangles: &[Triangle]) -> Vec<f32> {
    if triangles.len() > MAX_CHECKED_TRIANGLES {
        return vec![0.0; triangles.len()];
    }
    // Each distinct corner once: a mesh repeats a vertex in about six triangles, and a
    // repeat gives the same height.
    let mut bits: Vec<[u32; 3]> = triangles.iter().flat_map(|t| t.v.map(|v| v.to_array().map(f32::to_bits))).collect();
    bits.sort_unstable();
    bits.dedup();
    let corners: Vec<DVec3> = bits.iter().map(|b| Vec3A::from(b.map(f32::from_bits)).as_dvec3()).collect();
    triangles.par_iter().map(|triangle| clear_side(triangle, &corners)).collect()
}

/// [`clear_sides`] for one triangle against every corner `corners`.
fn clear_side(triangle: &Triangle, corners: &[DVec3]) -> f32 {
    let normal = triangle.normal().normalize_or(Vec3A::Z).as_dvec3();
    let bounds = triangle.bounds();
    let largest = f64::from(bounds.min.abs().max(bounds.max.abs()).max_element());
    // The smallest largest-coordinate of a point of the box, which bounds the offset.
    let nearest = (0..3)
        .map(|axis| {
            let (low, high) = (bounds.min[axis], bounds.max[axis]);
            if low <= 0.0 && high >= 0.0 { 0.0 } else { low.abs().min(high.abs()) }
        })
        .fold(0.0f32, f32::max);
    if !(normal.is_finite() && largest.is_finite() && f64::from(nearest) >= 0.5 * largest) {
        return 0.0;
    }
    let tolerance = largest * TOLERANCE;
    let origin = triangle.v[0].as_dvec3();
    let (mut front_clear, mut back_clear) = (true, true);
    for corner in corners {
        let height = (*corner - origin).dot(normal);
        front_clear &= height <= tolerance;
        back_clear &= height >= -tolerance;
        if !front_clear && !back_clear {
            return 0.0;
        }
    }
    if front_clear {
        1.0
    } else if back_clear {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 12 triangles of the box `low..high`, normals outwards.
    fn cuboid(low: Vec3A, high: Vec3A) -> Vec<Triangle> {
        let corner = |i: usize| Vec3A::select(glam::BVec3A::new(i & 1 != 0, i & 2 != 0, i & 4 != 0), high, low);
        // Each face as two triangles, counter-clockwise seen from outside.
        let faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        faces
            .iter()
            .flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]].map(|t| Triangle { v: t.map(corner) }))
            .collect()
    }

    #[test]
    fn a_box_is_clear_outside_on_every_face() {
        let faces = cuboid(Vec3A::new(1.0, 2.0, 3.0), Vec3A::new(2.0, 4.5, 3.5));
        let sides = clear_sides(&faces);
        for (face, side) in faces.iter().zip(&sides) {
            let centre = (face.v[0] + face.v[1] + face.v[2]) / 3.0;
            let outwards = face.normal().dot(centre - Vec3A::new(1.5, 3.25, 3.25)) > 0.0;
            assert_eq!(*side, if outwards { 1.0 } else { -1.0 }, "{face:?}");
        }
    }

    #[test]
    fn faces_that_see_another_box_are_not_clear() {
        let mut two = cuboid(Vec3A::new(1.0, 1.0, 1.0), Vec3A::new(2.0, 2.0, 2.0));
        two.extend(cuboid(Vec3A::new(3.0, 1.0, 1.0), Vec3A::new(4.0, 2.0, 2.0)));
        let sides = clear_sides(&two);
        let clear = |x: f32| two.iter().zip(&sides).filter(|(t, s)| **s != 0.0 && t.v.iter().all(|v| v.x == x)).count();
        // The faces at x = 2 and x = 3 face each other; the outer ends and the long sides
        // (the other box lies beside them, not in front) stay clear.
        assert_eq!((clear(2.0), clear(3.0)), (0, 0), "{sides:?}");
        assert_eq!((clear(1.0), clear(4.0)), (2, 2), "{sides:?}");
        assert_eq!(sides.iter().filter(|s| **s != 0.0).count(), 20);
    }

    #[test]
    fn triangles_near_the_origin_or_not_finite_are_not_checked() {
        // Passing by the camera: the offset at its points near the origin is too small.
        let near =
            Triangle { v: [Vec3A::new(-1.0, -1.0, 0.01), Vec3A::new(1.0, -1.0, 0.01), Vec3A::new(0.0, 1.0, 0.01)] };
        assert_eq!(clear_sides(&[near]), vec![0.0]);
        // The same a little further out, a face of a box around the camera, is checked.
        let around = cuboid(Vec3A::splat(-1.0), Vec3A::splat(1.0));
        assert!(clear_sides(&around).iter().all(|s| *s != 0.0));
        let far =
            Triangle { v: [Vec3A::new(5.0, 5.0, 5.0), Vec3A::new(6.0, 5.0, 5.0), Vec3A::new(5.0, f32::INFINITY, 5.0)] };
        assert_eq!(clear_sides(&[far]), vec![0.0]);
        let many = vec![far; MAX_CHECKED_TRIANGLES + 1];
        assert!(clear_sides(&many).iter().all(|s| *s == 0.0));
    }
}
