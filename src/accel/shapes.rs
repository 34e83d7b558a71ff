//! Spheres, plain or under an instance transform, in BVH order when there are enough
//! of them to pay for a tree (a scene of five spheres is scanned one by one).
//!
//! As for triangles, the closest hit is the smallest distance and then the first in
//! the input, whatever order the traversal meets the leaves in.

use super::build::Costs;
use super::bvh4::{AnyLeaves, BoxRay, Bvh4, ClosestLeaves, TooLarge};
use crate::geometry::{Aabb, InstancedSphere, Ray, Sphere};

/// Up to this many shapes are tested one by one.
const LINEAR_MAX: usize = 6;

/// SAH prices for shape leaves: a sphere test costs about one 4-wide node test.
const COSTS: Costs = Costs { width: 1, traversal: 1.0, max_leaf: 4 };

/// A bounded primitive other than a triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A sphere in world space.
    Sphere(Sphere),
    /// A sphere seen through a transform that is not a similarity.
    Instanced(InstancedSphere),
}

impl Shape {
    /// World bounds.
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Sphere(s) => s.bounds(),
            Shape::Instanced(s) => s.bounds(),
        }
    }

    /// The nearest hit in `(t_min, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max),
            Shape::Instanced(s) => s.intersect(ray, t_min, t_max),
        }
    }
}

/// Shapes ready to trace.
#[derive(Debug, Clone, Default)]
pub struct Shapes {
    shapes: Vec<Shape>,
    /// Slot → index in the input.
    sources: Vec<u32>,
    bvh: Option<Bvh4>,
}

impl Shapes {
    /// Stores `shapes` (in BVH order when there are more than a few).
    pub fn new(shapes: &[Shape]) -> Result<Shapes, TooLarge> {
        if shapes.len() <= LINEAR_MAX {
            return Ok(Shapes { shapes: shapes.to_vec(), sources: (0..shapes.len() as u32).collect(), bvh: None });
        }
        let bounds: Vec<Aabb> = shapes.iter().map(Shape::bounds).collect();
        let plan = Bvh4::plan(bounds, &COSTS)?;
        let mut sources = vec![0; plan.items()];
        let mut bvh = plan.finish(&mut sources[..], |ids, slots| slots.copy_from_slice(ids))?;
        let ordered: Vec<Shape> = sources.iter().map(|&i| shapes[i as usize]).collect();
        bvh.fit_prefetch(std::mem::size_of_val(&ordered[..]));
        Ok(Shapes { shapes: ordered, sources, bvh: Some(bvh) })
    }

    /// True if there is no shape.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Number of shapes.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// True if a BVH is used.
    pub fn has_bvh(&self) -> bool {
        self.bvh.is_some()
    }

    /// The shape in `slot`.
    pub fn shape(&self, slot: u32) -> &Shape {
        &self.shapes[slot as usize]
    }

    /// The input index of the shape in `slot`.
    pub fn source(&self, slot: u32) -> u32 {
        self.sources[slot as usize]
    }

    /// The box around every shape.
    pub fn bounds(&self) -> Aabb {
        self.shapes.iter().fold(Aabb::EMPTY, |acc, s| acc.union(s.bounds()))
    }

    /// The nearest hit in `(t_min, t_max)` as `(t, slot)`.
    #[inline]
    pub fn closest(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, u32)> {
        let mut leaves = Closest { shapes: &self.shapes, sources: &self.sources, ray, t_min, best: None };
        match &self.bvh {
            Some(bvh) => {
                bvh.closest(&BoxRay::new(ray, t_min), t_max, &mut leaves);
            }
            None => {
                leaves.test(0, self.shapes.len() as u32, t_max);
            }
        }
        leaves.best
    }

    /// True if any shape lies on the ray in `(t_min, t_max)`. Inlined into the shadow
    /// rays' test: left to the compiler it stayed a call per ray (bench-seed −0.7 %
    /// instructions inlined).
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let mut leaves = Any { shapes: &self.shapes, ray, t_min, t_max };
        match &self.bvh {
            Some(bvh) => bvh.any(&BoxRay::new(ray, t_min), t_max, &mut leaves),
            None => leaves.test(0, self.shapes.len() as u32),
        }
    }
}

// The leaf tests are named types rather than closures, as the triangles' are: a
// closure used by both the tree and the scan stayed a call per ray (the seed's
// spheres: 932 108 calls, a dozen instructions each only to set it up).

/// The closest-hit leaf test: the nearest shape so far.
struct Closest<'a> {
    shapes: &'a [Shape],
    sources: &'a [u32],
    ray: &'a Ray,
    t_min: f32,
    best: Option<(f32, u32)>,
}

impl ClosestLeaves for Closest<'_> {
    #[inline(always)]
    fn test(&mut self, first: u32, count: u32, t_max: f32) -> Option<f32> {
        let mut accepted = None;
        for slot in first..first + count {
            // Ties need a best hit to compete with; nudge the bound up by one ulp.
            let limit = if self.best.is_some() { t_max.next_up() } else { t_max };
            let Some(shape) = self.shapes.get(slot as usize) else { break };
            let Some(t) = shape.intersect(self.ray, self.t_min, limit) else { continue };
            let source = |s: u32| self.sources.get(s as usize).copied().unwrap_or(u32::MAX);
            if self.best.is_none_or(|(bt, bs)| t < bt || (t == bt && source(slot) < source(bs))) {
                self.best = Some((t, slot));
                accepted = Some(t);
            }
        }
        accepted
    }
}

/// The any-hit leaf test.
struct Any<'a> {
    shapes: &'a [Shape],
    ray: &'a Ray,
    t_min: f32,
    t_max: f32,
}

impl AnyLeaves for Any<'_> {
    #[inline(always)]
    fn test(&mut self, first: u32, count: u32) -> bool {
        let shapes = self.shapes.get(first as usize..(first + count) as usize).unwrap_or_default();
        for shape in shapes {
            if shape.intersect(self.ray, self.t_min, self.t_max).is_some() {
                return true;
            }
        }
        false
    }
}
