//! Four triangles tested against one ray at once: the watertight test of
//! [`super::Triangle`] on glam's 4-wide vectors (SSE2, no `unsafe`).
//!
//! Every lane performs exactly the scalar test's f32 operations in the same order, so a
//! lane's distance and barycentrics are bit-identical to [`super::Triangle::intersect`]
//! on that triangle; the f64 fallback for edge-function ties is the scalar one, run on
//! the lanes that need it. Unused lanes hold NaN corners, which fail every comparison.

use super::{Ray, Triangle, TriangleHit};
use glam::{BVec4A, Vec3A, Vec4};

/// Four triangles in structure-of-arrays form: `v[corner][axis]` holds the four lanes.
#[derive(Debug, Clone, Copy)]
pub struct Triangle4 {
    v: [[Vec4; 3]; 3],
}

/// The per-ray constants of the 4-wide watertight test (see [`super::RayPre`]).
#[derive(Debug, Clone, Copy)]
pub struct RayPre4 {
    k: [usize; 3],
    shear: [Vec4; 3],
    origin: [Vec4; 3],
}

impl RayPre4 {
    /// The constants for `ray`: the same permutation and shear as [`super::RayPre`].
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let pre = super::RayPre::new(ray);
        let (kx, ky, kz) = (pre.kx, pre.ky, pre.kz);
        let o = ray.origin.to_array();
        RayPre4 {
            k: [kx, ky, kz],
            shear: [Vec4::splat(pre.shear.x), Vec4::splat(pre.shear.y), Vec4::splat(pre.shear.z)],
            origin: [Vec4::splat(o[kx]), Vec4::splat(o[ky]), Vec4::splat(o[kz])],
        }
    }
}

/// What [`Triangle4::intersect`] found: per-lane distances and the unscaled
/// barycentric terms, and which lanes hit beyond `t_min`.
#[derive(Debug, Clone, Copy)]
pub struct Hit4 {
    /// Ray parameter per lane (meaningless where `mask` is clear).
    pub t: Vec4,
    /// Lanes that hit with `t > t_min` (bit i for lane i).
    pub mask: u32,
    v: Vec4,
    w: Vec4,
    inv_det: Vec4,
}

impl Hit4 {
    /// The full hit of lane `lane` (bit-identical to the scalar test).
    #[inline]
    pub fn lane(&self, lane: usize) -> TriangleHit {
        // Arrays: indexing a glam vector at run time is a `match`.
        let lane = lane & 3;
        let inv_det = self.inv_det.to_array()[lane];
        TriangleHit {
            t: self.t.to_array()[lane],
            b1: self.v.to_array()[lane] * inv_det,
            b2: self.w.to_array()[lane] * inv_det,
        }
    }

    /// Lanes whose distance is below `t_max` (strictly).
    #[inline]
    pub fn below(&self, t_max: f32) -> u32 {
        self.mask & self.t.cmplt(Vec4::splat(t_max)).bitmask()
    }

    /// Lanes whose distance is at most `t_max` (ties included, for the closest-hit rule).
    #[inline]
    pub fn at_most(&self, t_max: f32) -> u32 {
        self.mask & self.t.cmple(Vec4::splat(t_max)).bitmask()
    }
}

impl Triangle4 {
    /// Starts loading the block's cache lines (144 bytes from a 16-byte boundary: three
    /// lines, at 0, 64 and 128 bytes from its start). A hint only; nothing on other
    /// targets.
    #[inline(always)]
    pub fn prefetch(&self) {
        #[cfg(target_arch = "x86_64")]
        for corner in [&self.v[0][0], &self.v[1][1], &self.v[2][2]] {
            safe_arch::prefetch_t0(corner);
        }
    }

    /// Packs up to four triangles; missing lanes get NaN corners (never hit).
    pub fn pack(triangles: &[Triangle]) -> Self {
        let mut v = [[Vec4::NAN; 3]; 3];
        for (lane, tri) in triangles.iter().take(4).enumerate() {
            for (corner, p) in tri.v.iter().enumerate() {
                for axis in 0..3 {
                    v[corner][axis][lane] = p[axis];
                }
            }
        }
        Triangle4 { v }
    }

    /// The triangle in lane `lane` (NaN corners for an unused lane).
    pub fn get(&self, lane: usize) -> Triangle {
        let lane = lane & 3;
        let corner = |c: usize| Vec3A::new(self.v[c][0][lane], self.v[c][1][lane], self.v[c][2][lane]);
        Triangle { v: [corner(0), corner(1), corner(2)] }
    }

    /// Tests all four lanes against the ray of `pre`.
    #[inline(always)]
    pub fn intersect(&self, pre: &RayPre4, t_min: f32) -> Hit4 {
        let [kx, ky, kz] = pre.k;
        let [sx, sy, sz] = pre.shear;
        let [ox, oy, oz] = pre.origin;
        let [p0, p1, p2] = &self.v;
        // a = v0 − origin, then sheared: exactly the scalar test's expressions.
        let (az, bz, cz) = (p0[kz] - oz, p1[kz] - oz, p2[kz] - oz);
        let (ax, ay) = ((p0[kx] - ox) - sx * az, (p0[ky] - oy) - sy * az);
        let (bx, by) = ((p1[kx] - ox) - sx * bz, (p1[ky] - oy) - sy * bz);
        let (cx, cy) = ((p2[kx] - ox) - sx * cz, (p2[ky] - oy) - sy * cz);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        // Most blocks a ray reaches miss on every lane: give up before the ties and the
        // distance then. A lane whose edge functions have both signs misses whatever the
        // f64 redo gives, since a nonzero f32 edge function has the sign of the exact one
        // (rounding is monotonic) and so has the redo; so only the other lanes' ties are
        // redone. That gives the hits redoing every tie gave, but where a tiny f32 value's
        // f64 twin underflows to zero (coordinates near 1e-17), which keeps the exact sign.
        let mut miss = straddles(u, v, w);
        if miss.bitmask() == 0b1111 {
            return Hit4 { t: zero, mask: 0, v, w, inv_det: zero };
        }
        let tie = ((u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero)) & !miss).bitmask();
        if tie != 0 {
            [u, v, w] = redo_in_f64(tie, [ax, ay, bx, by, cx, cy], [u, v, w]);
            miss = straddles(u, v, w);
        }
        let inside = !miss;
        let det = u + v + w;
        let t_scaled = sz * (u * az + v * bz + w * cz);
        let inv_det = det.recip();
        let t = t_scaled * inv_det;
        let hit: BVec4A = inside & det.cmpne(zero) & t.cmpgt(Vec4::splat(t_min));
        Hit4 { t, mask: hit.bitmask(), v, w, inv_det }
    }
}

/// Lanes whose edge functions have both signs (the ray passes outside the triangle).
/// Through the smallest and largest of the three: fewer operations than three signs of
/// each kind. A lane with a NaN may come out either way; it never hits (its determinant
/// is NaN), and a lane with a zero and a NaN is never counted as straddling.
#[inline(always)]
fn straddles(u: Vec4, v: Vec4, w: Vec4) -> BVec4A {
    u.min(v).min(w).cmplt(Vec4::ZERO) & u.max(v).max(w).cmpgt(Vec4::ZERO)
}

/// Recomputes the edge functions of the lanes in `lanes` in f64, as the scalar test does
/// when any of them is exactly zero (a ray through an edge or a corner).
#[cold]
#[inline(never)]
fn redo_in_f64(lanes: u32, sheared: [Vec4; 6], uvw: [Vec4; 3]) -> [Vec4; 3] {
    let [ax, ay, bx, by, cx, cy] = sheared.map(|s| s.to_array().map(f64::from));
    let [mut u, mut v, mut w] = uvw.map(|e| e.to_array());
    for lane in (0..4).filter(|lane| lanes & (1 << lane) != 0) {
        u[lane] = (cx[lane] * by[lane] - cy[lane] * bx[lane]) as f32;
        v[lane] = (ax[lane] * cy[lane] - ay[lane] * cx[lane]) as f32;
        w[lane] = (bx[lane] * ay[lane] - by[lane] * ax[lane]) as f32;
    }
    [Vec4::from_array(u), Vec4::from_array(v), Vec4::from_array(w)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::RayPre;

    /// A small deterministic generator (SplitMix64) so the test needs no dependency.
    fn next(state: &mut u64) -> f32 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    }

    fn point(state: &mut u64) -> Vec3A {
        Vec3A::new(next(state), next(state), next(state))
    }

    #[test]
    fn every_lane_matches_the_scalar_test_bit_for_bit() {
        let mut s = 7u64;
        for _ in 0..2000 {
            let tris: Vec<Triangle> =
                (0..3).map(|_| Triangle { v: [point(&mut s), point(&mut s), point(&mut s)] }).collect();
            let packed = Triangle4::pack(&tris);
            let ray = Ray::new(point(&mut s) * 3.0, point(&mut s).normalize_or(Vec3A::Z));
            let (pre, pre4) = (RayPre::new(&ray), RayPre4::new(&ray));
            let hits = packed.intersect(&pre4, 0.0);
            assert_eq!(hits.mask & 0b1000, 0, "the padded lane never hits");
            for (lane, tri) in tris.iter().enumerate() {
                let scalar = tri.intersect(&ray, &pre, 0.0, f32::INFINITY);
                let wide = (hits.below(f32::INFINITY) & (1 << lane) != 0).then(|| hits.lane(lane));
                assert_eq!(scalar.map(|h| h.t.to_bits()), wide.map(|h| h.t.to_bits()));
                assert_eq!(scalar.map(|h| h.b1.to_bits()), wide.map(|h| h.b1.to_bits()));
                assert_eq!(scalar.map(|h| h.b2.to_bits()), wide.map(|h| h.b2.to_bits()));
            }
        }
    }

    #[test]
    fn edge_ties_take_the_f64_path_like_the_scalar_test() {
        // Rays straight down the shared diagonal of two triangles hit exactly an edge.
        let a = Triangle { v: [Vec3A::ZERO, Vec3A::X, Vec3A::new(1.0, 1.0, 0.0)] };
        let b = Triangle { v: [Vec3A::ZERO, Vec3A::new(1.0, 1.0, 0.0), Vec3A::Y] };
        let packed = Triangle4::pack(&[a, b]);
        for i in 0..100 {
            let s = i as f32 / 100.0;
            let ray = Ray::new(Vec3A::new(s, s, 2.0), -Vec3A::Z);
            let hits = packed.intersect(&RayPre4::new(&ray), 0.0);
            assert_ne!(hits.below(f32::INFINITY) & 0b11, 0, "ray {i} slipped through the shared edge");
            let pre = RayPre::new(&ray);
            for (lane, tri) in [a, b].iter().enumerate() {
                let scalar = tri.intersect(&ray, &pre, 0.0, f32::INFINITY).map(|h| h.t.to_bits());
                let wide = (hits.mask & (1 << lane) != 0).then(|| hits.t[lane].to_bits());
                assert_eq!(scalar, wide);
            }
        }
    }

    /// The test as it was before ties were redone only on lanes that may hit: every
    /// tie redone in f64, then the signs. Also says whether there was a tie.
    fn redo_every_tie(tri: &Triangle, ray: &Ray) -> (Option<[u32; 3]>, bool) {
        let pre = RayPre::new(ray);
        let (kx, ky, kz, s) = (pre.kx, pre.ky, pre.kz, pre.shear);
        let [a, b, c] = tri.v.map(|p| p - ray.origin);
        let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
        let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
        let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);
        let (mut u, mut v, mut w) = (cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax);
        let tie = u == 0.0 || v == 0.0 || w == 0.0;
        if tie {
            let f = f64::from;
            u = (f(cx) * f(by) - f(cy) * f(bx)) as f32;
            v = (f(ax) * f(cy) - f(ay) * f(cx)) as f32;
            w = (f(bx) * f(ay) - f(by) * f(ax)) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return (None, tie);
        }
        let det = u + v + w;
        let t = s.z * (u * a[kz] + v * b[kz] + w * c[kz]) * (1.0 / det);
        ((det != 0.0 && t > 0.0).then(|| [t, v * (1.0 / det), w * (1.0 / det)].map(f32::to_bits)), tie)
    }

    /// Compares both tests with [`redo_every_tie`] on four triangles and one ray; adds
    /// the lanes that had a tie to `tied` (misses, hits).
    fn same_as_redoing_every_tie(tris: &[Triangle], ray: &Ray, tied: &mut [usize; 2]) {
        let (pre, hits4) = (RayPre::new(ray), Triangle4::pack(tris).intersect(&RayPre4::new(ray), 0.0));
        for (lane, tri) in tris.iter().enumerate() {
            let (before, tie) = redo_every_tie(tri, ray);
            let wide = (hits4.below(f32::INFINITY) & (1 << lane) != 0)
                .then(|| hits4.lane(lane))
                .map(|h| [h.t, h.b1, h.b2].map(f32::to_bits));
            let scalar = tri.intersect(ray, &pre, 0.0, f32::INFINITY).map(|h| [h.t, h.b1, h.b2].map(f32::to_bits));
            assert_eq!((wide, scalar), (before, before), "lane {lane}: {tri:?} {ray:?}");
            tied[usize::from(before.is_some())] += usize::from(tie);
        }
    }

    #[test]
    fn ties_outside_the_triangle_miss_as_when_every_tie_was_redone() {
        let mut tied = [0; 2];
        // Corners and ray origins on a coarse lattice, rays along the axes and the
        // diagonals: many rays run exactly through an edge's line, inside the edge or
        // beyond its ends, so edge functions of zero meet every sign of the others.
        let mut s = 11u64;
        let mut lattice = |scale: f32| (next(&mut s) * 4.0).round() * scale;
        let dirs = [Vec3A::Z, -Vec3A::X, Vec3A::Y, Vec3A::new(1.0, 1.0, -1.0), Vec3A::new(-1.0, 0.0, 1.0)];
        for round in 0..3000 {
            let scale = [1.0, 0.5, 1e-3][round % 3];
            let mut corner = || Vec3A::new(lattice(scale), lattice(scale), lattice(scale));
            let tris: Vec<Triangle> = (0..4).map(|_| Triangle { v: [corner(), corner(), corner()] }).collect();
            let origin = Vec3A::new(lattice(scale), lattice(scale), lattice(scale)) - dirs[round % 5] * 8.0 * scale;
            same_as_redoing_every_tie(&tris, &Ray::new(origin, dirs[round % 5]), &mut tied);
        }
        // Rays through a point of an edge rounded to f32, which the f32 edge function
        // often finds exactly on it (zero) where f64 finds it beside (a sign): the redo
        // turns such lanes into misses.
        let mut s = 5u64;
        for _ in 0..20000 {
            let tris: Vec<Triangle> =
                (0..4).map(|_| Triangle { v: [point(&mut s), point(&mut s), point(&mut s)] }).collect();
            let dir = point(&mut s).normalize_or(Vec3A::Z);
            let [a, b, _] = tris[0].v;
            same_as_redoing_every_tie(&tris, &Ray::new(a + (b - a) * next(&mut s).abs() - dir * 3.0, dir), &mut tied);
        }
        // The inputs must make the cases this test is for.
        let [tied_misses, tied_hits] = tied;
        eprintln!("lanes with a tie: {tied_misses} missed, {tied_hits} hit");
        assert!(tied_misses > 500 && tied_hits > 100, "{tied_misses} tied misses, {tied_hits} tied hits");
    }

    #[test]
    fn lanes_round_trip() {
        let tri = Triangle { v: [Vec3A::X, Vec3A::Y, Vec3A::Z] };
        let packed = Triangle4::pack(&[tri]);
        assert_eq!(packed.get(0), tri);
        assert!(packed.get(1).v[0].is_nan());
    }
}
