//! Acceleration: a bounding volume hierarchy over every bounded primitive.
//!
//! Binned surface-area-heuristic build, 32-byte nodes with both children adjacent,
//! nearest-child-first traversal with a fixed stack (no allocation per ray), and an
//! any-hit traversal for shadow rays that stops at the first occluder.

mod bvh;

pub use bvh::{Bvh, BvhStats, TraversalRay};
