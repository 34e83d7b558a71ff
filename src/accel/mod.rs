//! Acceleration: 4-wide bounding volume hierarchies over the bounded primitives.
//!
//! A binned-SAH binary build (`build`, parallel for large inputs) is collapsed into
//! 4-wide nodes whose child boxes are tested at once (`bvh4`). Triangles live in
//! blocks of four in BVH order and are tested four at a time by the watertight test
//! ([`Triangles`]); spheres get their own, usually tiny, tree ([`Shapes`]). Small sets
//! skip the tree altogether. Coherent rays can go through the tree in packets of up to
//! [`PACKET`] (`packet`), with the same hits as one by one. Traversal allocates nothing
//! and takes no lock.

mod build;
mod bvh4;
mod packet;
mod shapes;
mod triangles;

pub use bvh4::{BoxRay, Bvh4, BvhStats, TooLarge, UNPREFETCHED_MAX_BYTES};
pub use packet::PACKET;
pub use shapes::{Shape, Shapes};
pub use triangles::{CACHED_MAX_TRIANGLES, TriangleSlotHit, Triangles};
