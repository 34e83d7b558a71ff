//! Triangles packed into the blocks of four the traversal tests, in the tree's order.

use super::super::bvh4::LeafSlots;
use crate::geometry::{Triangle, Triangle4};
use rayon::prelude::*;

/// How far ahead, in blocks, the triangles are prefetched: the block packed now
/// prefetches those of the block this many further on.
const PREFETCH_AHEAD: usize = 8;

/// The lanes' input indices of the blocks, four per block (a leaf item), cut by blocks.
pub(super) struct Lanes<'a>(pub &'a mut [u32]);

impl LeafSlots for Lanes<'_> {
    fn split_at(self, items: usize) -> (Self, Self) {
        let (mine, others) = self.0.split_at_mut(items * 4);
        (Lanes(mine), Lanes(others))
    }
}

/// The blocks whose lanes hold the input triangles `sources` names (four a block,
/// `u32::MAX` for padding, which only ends a block), packed in parallel. In tree order
/// the triangles are gathered from all over the input (long slivers that are neighbours
/// in space are far apart in the file), and the loads missed the cache at nearly every
/// triangle; so each block first prefetches the triangles of the block
/// [`PREFETCH_AHEAD`] further on. A hint only: the blocks are the same without it.
pub(super) fn pack_blocks(triangles: &[Triangle], sources: &[u32]) -> Vec<Triangle4> {
    // Collected in parallel: the first touch of 40 MB of blocks (1M triangles) is mostly
    // page faults, which then come on every thread.
    sources
        .par_chunks_exact(4)
        .enumerate()
        .map(|(block, lanes)| {
            let ahead = (block + PREFETCH_AHEAD) * 4;
            prefetch(triangles, sources.get(ahead..ahead + 4).unwrap_or_default());
            let used = lanes.iter().position(|&id| id == u32::MAX).unwrap_or(lanes.len());
            pack(triangles, &lanes[..used])
        })
        .collect()
}

/// Starts loading the triangles `ids` names.
#[inline(always)]
fn prefetch(triangles: &[Triangle], ids: &[u32]) {
    #[cfg(target_arch = "x86_64")]
    for triangle in ids.iter().filter_map(|&id| triangles.get(id as usize)) {
        // A triangle is 48 bytes and may straddle two cache lines.
        safe_arch::prefetch_t0(&triangle.v[0]);
        safe_arch::prefetch_t0(&triangle.v[2]);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (triangles, ids);
}

/// The block of triangles `ids` (at most four). Missing lanes repeat the first
/// triangle rather than holding NaN corners: a NaN lane never counts as missed, so every
/// block of a leaf that does not fill it went on to the distance and its division,
/// whereas a copy misses when its original does. A copy never wins: it hits where its
/// original does, at the same distance, after it in the block, and its slot's input
/// index (`u32::MAX`) loses every tie.
fn pack(triangles: &[Triangle], ids: &[u32]) -> Triangle4 {
    let mut lanes = [Triangle { v: [glam::Vec3A::NAN; 3] }; 4];
    for (lane, &id) in ids.iter().take(4).enumerate() {
        lanes[lane] = triangles[id as usize];
    }
    for lane in ids.len().clamp(1, 4)..4 {
        lanes[lane] = lanes[0];
    }
    Triangle4::pack(&lanes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;

    #[test]
    fn blocks_packed_in_parallel_are_the_blocks_of_their_lanes() {
        let triangles: Vec<Triangle> = (0..1000)
            .map(|i| {
                let p = Vec3A::new(i as f32, (i * 7 % 13) as f32, (i * 3 % 5) as f32);
                Triangle { v: [p, p + Vec3A::X, p + Vec3A::new(0.0, 1.0, i as f32 * 1e-3)] }
            })
            .collect();
        // 300 blocks in a scrambled order, every fifth one padded after one to three lanes.
        let mut sources = Vec::new();
        for block in 0..300u32 {
            let used = if block % 5 == 0 { 1 + block as usize % 3 } else { 4 };
            sources.extend(
                (0..4).map(|lane| if lane < used { (block * 37 + lane as u32 * 251) % 1000 } else { u32::MAX }),
            );
        }
        let bits = |block: &Triangle4| {
            (0..4).map(|lane| block.get(lane).v.map(|c| c.to_array().map(f32::to_bits))).collect::<Vec<_>>()
        };
        let packed = pack_blocks(&triangles, &sources);
        assert_eq!(packed.len(), 300);
        for (block, lanes) in packed.iter().zip(sources.chunks_exact(4)) {
            let used: Vec<u32> = lanes.iter().copied().take_while(|&id| id != u32::MAX).collect();
            assert_eq!(bits(block), bits(&pack(&triangles, &used)), "lanes {lanes:?}");
        }
    }
}
