//! Triangles in blocks of four, in BVH order: the fast path for meshes.
//!
//! Each triangle gets a *slot* (`4 × block + lane`; in a small mesh built over pieces of
//! its triangles, one in each leaf that holds a piece of it); the closest hit is the smallest
//! distance and, among equal distances, the triangle that came first in the input, so
//! the answer depends neither on the order in which the traversal meets the leaves nor
//! on how the tree was built (its leaf order), and testing every input triangle in
//! order with a strict `<` finds the same hit.

use super::build::{Costs, leaf_primitives};
use super::bvh4::{AnyLeaves, BoxRay, Bvh4, BvhStats, ClosestLeaves, TooLarge};
use super::packet::{BoxRays, PACKET, PacketBox};
use crate::geometry::{Aabb, Ray, RayPre4, Triangle, Triangle4, TriangleHit};
use leaves::{Any, Closest, PerRay};
use pack::{Lanes, pack_blocks};
use rayon::prelude::*;
use split::Splits;

mod leaves;
mod pack;
mod split;

/// Up to this many blocks are scanned one by one: a tree costs more than it saves.
const LINEAR_MAX_BLOCKS: usize = 2;

/// SAH prices for triangle leaves: one 4-wide node test against one 4-wide triangle test.
const COSTS: Costs = Costs { width: 4, traversal: 1.0, max_leaf: 8 };

/// The prices for meshes of at most [`CACHED_MAX_TRIANGLES`]: a node visit at 0.7 of a
/// block test, so leaves split more. Such a tree (blocks of 144 bytes, a 128-byte node
/// per ~3 blocks; about 770 KB at the largest) stays within a core's L2 or close to it
/// (512 KiB on the EPYC measured, 1–2 MiB on newer cores), where a node visit is its ~25
/// operations against a block's ~40; on big meshes nearly every node visit misses the
/// cache, and the same price made the 1M soup's and slivers' rays 9–19 % slower (README,
/// *Big meshes*). Measured by instructions (one thread, `benches/instructions.py`,
/// `ray_instructions.py`): the 800 × 800 gem −5.5 %, the bunny_1k scene −2.7 %, the
/// seed's 27 renders −0.8 %, 4 096-triangle soups and height fields −4.3 … +0.3 % a ray.
/// The images do not depend on the tree.
const CACHED_COSTS: Costs = Costs { traversal: 0.7, ..COSTS };

/// The largest mesh whose tree is built with the prices of a cache-resident tree (a
/// node visit at 0.7 of a block test rather than 1).
pub const CACHED_MAX_TRIANGLES: usize = 16 * 1024;

/// Meshes of at most this many triangles are also built over pieces of their
/// triangles ([`SPLITS`]), and the tree the SAH prices cheapest is kept: up to four
/// builds cost little this small (one takes about 3 ms at 4 096 triangles; bunny_1k's
/// whole build went from 0.8 to 2–3 ms), and a cut that cuts nothing is not built.
pub const SPLIT_MAX_TRIANGLES: usize = 4096;

/// The cuts tried on small meshes (README, *What is built*). Of the course's 50 scenes
/// the SAH cuts three: the transparent bars by the first (5.9 % fewer instructions at
/// 300 × 300), `scene4_10` by the second and the gem by the third (3.4 %); the others
/// keep whole triangles. Finer cuts (up to 8 and 16 pieces, finer levels) were never
/// the cheapest there.
const SPLITS: [Splits; 3] = [
    Splits { pieces: 2, level: 2, slack: 0.0 },
    Splits { pieces: 4, level: 2, slack: 0.0 },
    Splits { pieces: 4, level: 3, slack: 8.0 },
];

/// A tree must be this much cheaper by the SAH to be kept over the tree of whole
/// triangles (whose blocks are fewer).
const SPLIT_GAIN: f32 = 0.99;

/// The nearest triangle hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleSlotHit {
    /// Distance and barycentrics.
    pub hit: TriangleHit,
    /// Where the triangle is stored ([`Triangles::triangle`], [`Triangles::source`]).
    pub slot: u32,
}

/// A set of triangles ready to trace, with a 4-wide BVH when it pays.
#[derive(Debug, Clone, Default)]
pub struct Triangles {
    blocks: Vec<Triangle4>,
    /// Slot → index in the input; `u32::MAX` for the padding lanes.
    sources: Vec<u32>,
    bvh: Option<Bvh4>,
    /// True if the tree was built over pieces of the triangles ([`SPLITS`]).
    cut: bool,
    /// The input's triangles (a cut triangle may have several slots).
    count: usize,
}

impl Triangles {
    /// Packs `triangles` (a BVH over them when there are more than a few).
    pub fn new(triangles: &[Triangle]) -> Result<Triangles, TooLarge> {
        if triangles.len() <= LINEAR_MAX_BLOCKS * 4 {
            // The input order, padded to whole blocks.
            let slots = triangles.len().div_ceil(4) * 4;
            let sources: Vec<u32> =
                (0..slots as u32).map(|s| if (s as usize) < triangles.len() { s } else { u32::MAX }).collect();
            return Ok(Triangles {
                blocks: pack_blocks(triangles, &sources),
                sources,
                bvh: None,
                cut: false,
                count: triangles.len(),
            });
        }
        let costs = if triangles.len() <= CACHED_MAX_TRIANGLES { &CACHED_COSTS } else { &COSTS };
        let whole = triangles.par_iter().map(Triangle::bounds).collect();
        let (mut bvh, mut sources) = Self::tree(whole, None, costs)?;
        let mut cut = false;
        if triangles.len() <= SPLIT_MAX_TRIANGLES {
            let mut price = bvh.sah_cost(costs.traversal) * SPLIT_GAIN;
            for splits in &SPLITS {
                let (bounds, owners) = split::pieces(triangles, splits);
                if bounds.len() == triangles.len() {
                    // Nothing was cut (triangles small against the mesh): the same tree.
                    continue;
                }
                // A cut whose tree cannot be built is not a reason to fail the mesh.
                let Ok((candidate, candidate_sources)) = Self::tree(bounds, Some(&owners), costs) else { continue };
                let candidate_price = candidate.sah_cost(costs.traversal);
                if candidate_price < price {
                    (bvh, sources, cut, price) = (candidate, candidate_sources, true, candidate_price);
                }
            }
        }
        let blocks = pack_blocks(triangles, &sources);
        bvh.fit_prefetch(std::mem::size_of_val(&blocks[..]));
        Ok(Triangles { blocks, sources, bvh: Some(bvh), cut, count: triangles.len() })
    }

    /// The tree over boxes `bounds`, each of a whole triangle or, with `owners`, of a
    /// piece of triangle `owners[i]`; and its lanes' input indices (a triangle once per
    /// leaf it has pieces in).
    fn tree(bounds: Vec<Aabb>, owners: Option<&[u32]>, costs: &Costs) -> Result<(Bvh4, Vec<u32>), TooLarge> {
        let plan = Bvh4::plan_references(bounds, owners, costs)?;
        let mut sources = vec![u32::MAX; plan.items() * 4];
        // A leaf's lanes are exactly its distinct triangles' (rounded up to whole blocks):
        // the build sized it with the same `leaf_primitives`.
        let bvh = plan.finish(Lanes(&mut sources), |ids, Lanes(lanes)| {
            for (lane, source) in lanes.iter_mut().zip(leaf_primitives(ids, owners)) {
                *lane = source;
            }
        })?;
        Ok((bvh, sources))
    }

    /// True if there is no triangle.
    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    /// Number of input triangles.
    pub fn triangle_count(&self) -> usize {
        self.count
    }

    /// Number of slots (four per block, padding included; a triangle of a cut mesh
    /// may have several).
    pub fn slots(&self) -> usize {
        self.sources.len()
    }

    /// True if the tree was built over pieces of the triangles: a small mesh whose
    /// tree the SAH prices cheaper so (`SPLIT_MAX_TRIANGLES`). The hits are the same.
    pub fn is_cut(&self) -> bool {
        self.cut
    }

    /// True if a BVH is used.
    pub fn has_bvh(&self) -> bool {
        self.bvh.is_some()
    }

    /// True if the tree's traversal prefetches (false without a tree): see
    /// [`crate::accel::UNPREFETCHED_MAX_BYTES`].
    pub fn prefetches(&self) -> bool {
        self.bvh.as_ref().is_some_and(Bvh4::prefetches)
    }

    /// The tree's figures, if there is a tree.
    pub fn stats(&self) -> Option<BvhStats> {
        self.bvh.as_ref().map(Bvh4::stats)
    }

    /// Bytes of the traced form: tree nodes, triangle blocks and the slot → input map.
    pub fn memory_bytes(&self) -> usize {
        let nodes = self.stats().map_or(0, |s| s.bytes);
        nodes + std::mem::size_of_val(&self.blocks[..]) + std::mem::size_of_val(&self.sources[..])
    }

    /// The triangle in `slot`.
    pub fn triangle(&self, slot: u32) -> Triangle {
        self.blocks[slot as usize / 4].get(slot as usize % 4)
    }

    /// The input index of the triangle in `slot` (`u32::MAX` for padding).
    pub fn source(&self, slot: u32) -> u32 {
        self.sources[slot as usize]
    }

    /// The box around every triangle.
    pub fn bounds(&self) -> Aabb {
        (0..self.slots() as u32)
            .filter(|&slot| self.source(slot) != u32::MAX)
            .fold(Aabb::EMPTY, |acc, slot| acc.union(self.triangle(slot).bounds()))
    }

    /// The nearest hit in `(t_min, t_max)`.
    #[inline]
    pub fn closest(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<TriangleSlotHit> {
        let mut leaves =
            Closest { blocks: &self.blocks, sources: &self.sources, pre: RayPre4::new(ray), t_min, best: None };
        match &self.bvh {
            Some(bvh) => {
                bvh.closest(&BoxRay::new(ray, t_min), t_max, &mut leaves);
            }
            None => {
                leaves.test(0, self.blocks.len() as u32, t_max);
            }
        }
        leaves.best
    }

    /// True if any triangle lies on the ray in `(t_min, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let mut leaves = Any { blocks: &self.blocks, ray, pre: None, t_min, t_max, found: None };
        self.any(ray, &mut leaves)
    }

    /// [`Triangles::occluded`], trying first the block in `hint` (the one that blocked
    /// this light's previous shadow ray, which neighbouring pixels usually share) and
    /// leaving there the block that blocks this ray, or no block (`u32::MAX`) if none
    /// does: the pixel after a lit one is usually lit too, and testing a stale block
    /// for it was pure cost (−0.5 % of the gem's and bench-seed's instructions). The
    /// answer is the same with any hint — a yes from one block is a yes — so images do
    /// not depend on it.
    #[inline]
    pub fn occluded_hinted(&self, ray: &Ray, t_min: f32, t_max: f32, hint: &mut u32) -> bool {
        let mut pre = None;
        if let Some(block) = self.blocks.get(*hint as usize)
            && block.intersect(pre.insert(RayPre4::new(ray)), t_min).below(t_max) != 0
        {
            return true;
        }
        let mut leaves = Any { blocks: &self.blocks, ray, pre, t_min, t_max, found: None };
        let blocked = self.any(ray, &mut leaves);
        *hint = leaves.found.unwrap_or(u32::MAX);
        blocked
    }

    /// [`Triangles::closest`] for each of up to [`PACKET`] rays at once (`out[i]` for
    /// `rays[i]`): the same hits, bit for bit, fewer node visits for coherent rays.
    /// Rays that do not share the signs of their direction components are traced one
    /// by one.
    pub fn closest_packet(&self, rays: &[Ray], t_min: f32, t_max: f32, out: &mut [Option<TriangleSlotHit>]) {
        let n = rays.len().min(out.len()).min(PACKET);
        if n == 0 {
            return;
        }
        let packet = self.bvh.as_ref().zip(PacketBox::new(&rays[..n], t_min));
        let Some((bvh, packet)) = packet.filter(|_| n > 1) else {
            for (ray, hit) in rays.iter().zip(out.iter_mut()).take(n) {
                *hit = self.closest(ray, t_min, t_max);
            }
            return;
        };
        let mut leaves = PerRay::new(&rays[..n], |pre| Closest {
            blocks: &self.blocks,
            sources: &self.sources,
            pre,
            t_min,
            best: None,
        });
        let mut t_maxs = [t_max; PACKET];
        bvh.closest_packet(&packet, &mut BoxRays::new(&rays[..n], t_min), &mut t_maxs[..n], &mut leaves);
        for (hit, leaf) in out.iter_mut().zip(leaves.leaves.iter()).take(n) {
            *hit = leaf.best;
        }
    }

    /// [`Triangles::occluded`] for each of up to [`PACKET`] rays at once (`out[i]` for
    /// `rays[i]`), as [`Triangles::closest_packet`].
    pub fn occluded_packet(&self, rays: &[Ray], t_min: f32, t_max: f32, out: &mut [bool]) {
        let n = rays.len().min(out.len()).min(PACKET);
        if n == 0 {
            return;
        }
        let packet = self.bvh.as_ref().zip(PacketBox::new(&rays[..n], t_min));
        let Some((bvh, packet)) = packet.filter(|_| n > 1) else {
            for (ray, blocked) in rays.iter().zip(out.iter_mut()).take(n) {
                *blocked = self.occluded(ray, t_min, t_max);
            }
            return;
        };
        // `PerRay` hands each ray's test its constants before its first leaf, so the
        // ray here only fills the field.
        let mut leaves = PerRay::new(&rays[..n], |pre| Any {
            blocks: &self.blocks,
            ray: &rays[0],
            pre: Some(pre),
            t_min,
            t_max,
            found: None,
        });
        out[..n].fill(false);
        bvh.any_packet(
            &packet,
            &mut BoxRays::new(&rays[..n], t_min),
            &[t_max; PACKET][..n],
            &mut out[..n],
            &mut leaves,
        );
    }

    #[inline(always)]
    fn any(&self, ray: &Ray, leaves: &mut Any<'_>) -> bool {
        match &self.bvh {
            Some(bvh) => bvh.any(&BoxRay::new(ray, leaves.t_min), leaves.t_max, leaves),
            None => leaves.test(0, self.blocks.len() as u32),
        }
    }
}

#[cfg(test)]
mod tests;
