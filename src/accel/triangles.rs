//! Triangles in blocks of four, in BVH order: the fast path for meshes.
//!
//! Each triangle gets a *slot* (`4 × block + lane`); the closest hit is the smallest
//! distance and, among equal distances, the smallest slot, so the answer does not
//! depend on the order in which the traversal meets the leaves, and a linear scan over
//! the same slots finds the same hit.

use super::build::Costs;
use super::bvh4::{BoxRay, Bvh4, BvhStats, TooLarge};
use crate::geometry::{Aabb, Ray, RayPre4, Triangle, Triangle4, TriangleHit};

/// Up to this many blocks are scanned one by one: a tree costs more than it saves.
const LINEAR_MAX_BLOCKS: usize = 2;

/// SAH prices for triangle leaves: one 4-wide node test against one 4-wide triangle test.
const COSTS: Costs = Costs { width: 4, traversal: 1.0, max_leaf: 8 };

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
}

impl Triangles {
    /// Packs `triangles` (a BVH over them when there are more than a few).
    pub fn new(triangles: &[Triangle]) -> Result<Triangles, TooLarge> {
        let mut set = Triangles::default();
        if triangles.len() <= LINEAR_MAX_BLOCKS * 4 {
            let ids: Vec<u32> = (0..triangles.len() as u32).collect();
            for chunk in ids.chunks(4) {
                set.push_block(triangles, chunk);
            }
            return Ok(set);
        }
        let bounds: Vec<Aabb> = triangles.iter().map(Triangle::bounds).collect();
        let mut blocks = Vec::with_capacity(triangles.len().div_ceil(4) + triangles.len() / 8);
        let mut sources = Vec::with_capacity(blocks.capacity() * 4);
        let bvh = Bvh4::build(&bounds, &COSTS, |ids| {
            let first = blocks.len() as u32;
            for chunk in ids.chunks(4) {
                blocks.push(pack(triangles, chunk));
                sources.extend((0..4).map(|lane| chunk.get(lane).copied().unwrap_or(u32::MAX)));
            }
            (first, blocks.len() as u32 - first)
        })?;
        Ok(Triangles { blocks, sources, bvh: Some(bvh) })
    }

    fn push_block(&mut self, triangles: &[Triangle], ids: &[u32]) {
        self.blocks.push(pack(triangles, ids));
        self.sources.extend((0..4).map(|lane| ids.get(lane).copied().unwrap_or(u32::MAX)));
    }

    /// True if there is no triangle.
    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    /// Number of slots (four per block, padding included).
    pub fn slots(&self) -> usize {
        self.sources.len()
    }

    /// True if a BVH is used.
    pub fn has_bvh(&self) -> bool {
        self.bvh.is_some()
    }

    /// The tree's figures, if there is a tree.
    pub fn stats(&self) -> Option<BvhStats> {
        self.bvh.as_ref().map(Bvh4::stats)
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
        let pre = RayPre4::new(ray);
        let mut best: Option<TriangleSlotHit> = None;
        let mut leaf = |first: u32, count: u32, t_max: f32| {
            let mut accepted = None;
            for block in first..first + count {
                let hits = self.blocks[block as usize].intersect(&pre, t_min);
                // Equal distances compete on the slot, so ties are only possible once
                // there is a best hit.
                let mut lanes = if best.is_some() { hits.at_most(t_max) } else { hits.below(t_max) };
                while lanes != 0 {
                    let lane = lanes.trailing_zeros() as usize;
                    lanes &= lanes - 1;
                    let hit = hits.lane(lane);
                    let slot = block * 4 + lane as u32;
                    if best.is_none_or(|b| hit.t < b.hit.t || (hit.t == b.hit.t && slot < b.slot)) {
                        best = Some(TriangleSlotHit { hit, slot });
                        accepted = Some(hit.t);
                    }
                }
            }
            accepted
        };
        match &self.bvh {
            Some(bvh) => {
                bvh.closest(&BoxRay::new(ray, t_min), t_max, leaf);
            }
            None => {
                leaf(0, self.blocks.len() as u32, t_max);
            }
        }
        best
    }

    /// True if any triangle lies on the ray in `(t_min, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let pre = RayPre4::new(ray);
        let leaf = |first: u32, count: u32| {
            self.blocks[first as usize..(first + count) as usize]
                .iter()
                .any(|block| block.intersect(&pre, t_min).below(t_max) != 0)
        };
        match &self.bvh {
            Some(bvh) => bvh.any(&BoxRay::new(ray, t_min), t_max, leaf),
            None => leaf(0, self.blocks.len() as u32),
        }
    }
}

fn pack(triangles: &[Triangle], ids: &[u32]) -> Triangle4 {
    let mut lanes = [Triangle { v: [glam::Vec3A::NAN; 3] }; 4];
    for (lane, &id) in ids.iter().take(4).enumerate() {
        lanes[lane] = triangles[id as usize];
    }
    Triangle4::pack(&lanes[..ids.len().min(4)])
}
