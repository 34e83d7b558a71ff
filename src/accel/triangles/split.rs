//! Triangles cut into pieces with tighter boxes before a small mesh's tree is built.
//!
//! A triangle that lies across its box (a face of a rotated box, a gem's long facet)
//! leaves most of the box empty, and every ray through that emptiness reaches its leaf
//! and tests it. Cut at a plane, each half has its own, smaller box, and the build can
//! put the halves in different leaves (early split clipping, Ernst & Greiner 2007,
//! with the grid planes of Karras & Aila 2013, so that the pieces of neighbouring
//! triangles share their faces). Each piece names its whole triangle: a ray that
//! reaches any of its leaves tests the whole triangle, so the hits are the triangle's
//! own, and the closest hit (by distance, then input order) is the same whichever
//! leaves a ray visits. What the cuts change is which leaves those are.
//!
//! Written here: the BVH crates we looked at (`bvh`, `obvhs`) build over the
//! primitives' own boxes and cannot take boxes we cut.

use crate::geometry::{Aabb, Triangle};
use arrayvec::ArrayVec;
use glam::{DVec3, Vec3A};

/// How far a mesh's triangles are cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Splits {
    /// Most pieces a triangle is cut into (a power of two: each cut halves a piece).
    pub pieces: usize,
    /// A piece is not cut once its longest side (relative to the mesh's box on that
    /// axis) is at most 2^−`level`.
    pub level: u32,
    /// Nor once its box's half area is at most `slack` times its own area (0: cut
    /// whatever the fit).
    pub slack: f64,
}

/// The pieces of `triangles` under `splits`: their boxes and, for each, the index of
/// its triangle. Every triangle has at least one piece, and every point of a triangle
/// is in the box of one of its pieces.
pub(super) fn pieces(triangles: &[Triangle], splits: &Splits) -> (Vec<Aabb>, Vec<u32>) {
    let mesh = triangles.iter().fold(Aabb::EMPTY, |bounds, triangle| bounds.union(triangle.bounds()));
    let grid = Grid { origin: mesh.min.as_dvec3(), size: (mesh.max - mesh.min).as_dvec3() };
    let mut boxes = Vec::with_capacity(triangles.len());
    let mut owners = Vec::with_capacity(triangles.len());
    let mut cut = Vec::new();
    for (index, triangle) in triangles.iter().enumerate() {
        let whole = triangle.bounds();
        cut.clear();
        if grid.is_finite() && whole.min.is_finite() && whole.max.is_finite() {
            cut_into(&grid, Polygon::from_iter(triangle.v.map(Vec3A::as_dvec3)), 1, splits, &mut cut);
        }
        if cut.len() <= 1 {
            boxes.push(whole);
        } else {
            boxes.extend(cut.iter().map(|piece| piece_box(piece, &whole)));
        }
        owners.resize(boxes.len(), index as u32);
    }
    (boxes, owners)
}

/// A convex piece of a triangle: three corners, and one more per cut at most.
type Polygon = ArrayVec<DVec3, 8>;

/// The mesh's box, whose power-of-two subdivisions give the cutting planes.
struct Grid {
    origin: DVec3,
    size: DVec3,
}

impl Grid {
    fn is_finite(&self) -> bool {
        self.origin.is_finite() && self.size.is_finite()
    }

    /// The plane of the coarsest subdivision of the grid on `axis` strictly between
    /// `low` and `high`, as an `f32` (so that both sides of a cut meet on a value the
    /// boxes hold exactly).
    fn plane(&self, axis: usize, low: f64, high: f64) -> Option<f64> {
        let (origin, size) = (self.origin[axis], self.size[axis]);
        if !(size > 0.0) {
            return None;
        }
        let from = (low - origin) / size;
        (1..=24).find_map(|level| {
            let cells = f64::from(1u32 << level);
            let plane = f64::from((origin + ((from * cells).floor() + 1.0) / cells * size) as f32);
            (plane > low && plane < high).then_some(plane)
        })
    }
}

/// Cuts `piece` (one of `share` pieces of its triangle so far) while `splits` allows,
/// pushing the pieces that are left onto `out`.
fn cut_into(grid: &Grid, piece: Polygon, share: usize, splits: &Splits, out: &mut Vec<Polygon>) {
    let (low, high) = extent(&piece);
    let relative = (high - low) / grid.size.max(DVec3::splat(f64::MIN_POSITIVE));
    let axis = if relative.x >= relative.y && relative.x >= relative.z {
        0
    } else if relative.y >= relative.z {
        1
    } else {
        2
    };
    let side = high - low;
    let box_area = side.x * side.y + side.y * side.z + side.z * side.x;
    let worth_it = share * 2 <= splits.pieces
        && relative[axis] > 0.5f64.powi(splits.level as i32)
        && box_area > splits.slack * area(&piece);
    let halves = worth_it.then(|| grid.plane(axis, low[axis], high[axis])).flatten().map(|at| clip(&piece, axis, at));
    match halves {
        Some((below, above)) if below.len() >= 3 && above.len() >= 3 => {
            cut_into(grid, below, share * 2, splits, out);
            cut_into(grid, above, share * 2, splits, out);
        }
        _ => out.push(piece),
    }
}

/// The two sides of `piece` cut at `axis = at` (corners on the plane in both).
fn clip(piece: &Polygon, axis: usize, at: f64) -> (Polygon, Polygon) {
    let (mut below, mut above) = (Polygon::new(), Polygon::new());
    for (i, &p) in piece.iter().enumerate() {
        let q = piece[(i + 1) % piece.len()];
        if p[axis] <= at {
            below.push(p);
        }
        if p[axis] >= at {
            above.push(p);
        }
        if (p[axis] < at && q[axis] > at) || (p[axis] > at && q[axis] < at) {
            let mut crossing = p + (q - p) * ((at - p[axis]) / (q[axis] - p[axis]));
            crossing[axis] = at;
            below.push(crossing);
            above.push(crossing);
        }
    }
    (below, above)
}

fn extent(piece: &Polygon) -> (DVec3, DVec3) {
    piece.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(low, high), p| (low.min(*p), high.max(*p)))
}

fn area(piece: &Polygon) -> f64 {
    let Some(&first) = piece.first() else { return 0.0 };
    let twice: DVec3 = piece.windows(2).skip(1).map(|pair| (pair[0] - first).cross(pair[1] - first)).sum();
    0.5 * twice.length()
}

/// The box of `piece` in `f32`, widened so that it holds the exact piece: its crossing
/// corners were rounded once in `f64` (errors of about 2⁻⁵² of the coordinates'
/// size), so a margin of 2⁻³⁰ of the triangle's largest coordinate covers them with room
/// to spare, and the `f32` rounding is outwards. Clamped to the whole triangle's box,
/// which holds every piece exactly.
fn piece_box(piece: &Polygon, whole: &Aabb) -> Aabb {
    let (low, high) = extent(piece);
    let scale = whole.min.abs().max(whole.max.abs()).max_element() as f64;
    let margin = DVec3::splat(scale * 2f64.powi(-30));
    let (down, up) = ((low - margin).to_array().map(at_most), (high + margin).to_array().map(at_least));
    Aabb { min: Vec3A::from(down).max(whole.min), max: Vec3A::from(up).min(whole.max) }
}

/// The largest `f32` at most `x`.
fn at_most(x: f64) -> f32 {
    let nearest = x as f32;
    if f64::from(nearest) > x { nearest.next_down() } else { nearest }
}

/// The smallest `f32` at least `x`.
fn at_least(x: f64) -> f32 {
    let nearest = x as f32;
    if f64::from(nearest) < x { nearest.next_up() } else { nearest }
}

#[cfg(test)]
mod tests;
