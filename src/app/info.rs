//! `raytracer info`: what a scene holds, as the renderer sees it.

use super::{emit, outln};
use crate::error::Error;
use crate::scene;
use crate::world::World;
use std::path::Path;

/// `raytracer info SCENE`.
pub fn info(path: &Path) -> Result<(), Error> {
    let mut out = String::new();
    let desc = scene::load(path)?;
    let world = World::build(&desc, 1, 1)?;
    let b = world.bounds();
    let origin = world.origin;
    outln!(out, "scene: {}", path.display());
    let c = &desc.camera;
    let projection = match c.projection {
        crate::scene::Projection::Orthographic { size } => format!("orthographic, size {size}"),
        crate::scene::Projection::Perspective { angle_deg } => format!("perspective, angle {angle_deg}°"),
    };
    outln!(out, "camera: {projection}, center {:.4}, direction {:.4}, up {:.4}", c.center, c.direction, c.up);
    outln!(
        out,
        "objects: {} ({} triangles, {} planes)",
        desc.objects.len(),
        desc.triangle_count(),
        world.plane_count()
    );
    outln!(out, "lights: {}", desc.lights.len());
    for light in &desc.lights {
        match light {
            crate::scene::LightDesc::Directional { direction, color } => {
                outln!(out, "  directional: direction {direction:.4}, color {color:.4}")
            }
            crate::scene::LightDesc::Point { position, color, attenuation } => {
                outln!(out, "  point: position {position:.4}, color {color:.4}, attenuation {attenuation:?}")
            }
        }
    }
    outln!(out, "materials: {}", desc.materials.len());
    if !b.is_empty() {
        let (min, max) = (origin + b.min.as_dvec3(), origin + b.max.as_dvec3());
        outln!(out, "bounds (bounded primitives): {min:.4} .. {max:.4}");
    }
    outln!(out, "acceleration: {}", if world.has_bvh() { "BVH" } else { "none (few primitives)" });
    outln!(
        out,
        "closed surfaces: {} of {} bounded primitives (shadow rays into them are not traced)",
        world.enclosing_primitive_count(),
        world.primitive_count()
    );
    outln!(
        out,
        "clear-sided triangles: {} (rays leaving them into the clear side skip the triangles)",
        world.clear_triangle_count()
    );
    for warning in &desc.warnings {
        outln!(out, "warning: {warning}");
    }
    emit(&out);
    Ok(())
}
