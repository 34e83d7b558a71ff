//! The Whitted integrator: direct Phong/Blinn light with shadow rays, mirror
//! reflection and refraction, recursing up to `bounces` while the weight allows.
//!
//! A course command line such as
//! `-shadows -bounces 5 -weight 0.01 -shade_back` drives it through [`RenderSettings`].
//! The camera ray returns a [`Sample`] carrying every pass; secondary rays only colour.
//!
//! One trace can serve several bounce limits at once
//! ([`Integrator::sample_hit_shared`]): the ray tree of the deepest limit holds every
//! shallower one's (nothing but the depth decides whether a bounce is traced), so each
//! limit's colours are summed from it by the same operations as a render of its own.

use crate::aov::{Aov, DEPTH_BACKGROUND, PassSet};
use crate::film::sample::Sample;
use crate::geometry::{Ray, spawn_ray};
use crate::scene::Material;
use crate::settings::{RenderSettings, SpecularModel};
use crate::world::{SurfaceHit, World};
use glam::{Vec3, Vec3A};

mod hints;
mod shared;
#[cfg(test)]
mod tests;

pub use hints::OccluderHints;
pub use shared::{SHARED_LIMITS, SharedSample};

/// The largest magnitude of a secondary ray's colour, per channel: brighter is
/// saturated to it. A reflective or transparent colour above 1 multiplies the light at
/// every bounce (10⁸ after five, 5⁶⁴ ≈ 10⁴⁵ after 64), and no limit on single values can
/// stop that without refusing scenes that render fine at few bounces, so the sum is
/// bounded where it compounds instead. No scene that stays below it is changed (the
/// course's colours are at most a few units). With it, and the scene limits (numbers
/// ≤ 10⁸, at most 2·10⁷ lights, falloff ≥ [`crate::world::light::MIN_FALLOFF`]), a
/// hit's terms are bounded: ambient ≤ 10¹⁶, diffuse and specular ≤ 2·10⁷ · 10⁸ · 10¹⁴ =
/// 2·10²⁹ each, reflection and transmission ≤ 10⁸ · 10²⁰; so a sample is below 5·10²⁹,
/// and a pixel's filter sums over at most 4096 samples × 33² pixels below 2·10³⁶, a
/// hundred times below f32's 3.4·10³⁸.
pub const RADIANCE_CEILING: f32 = 1e20;

/// `c` with each channel saturated to ±[`RADIANCE_CEILING`].
#[inline]
fn saturate(c: Vec3A) -> Vec3A {
    c.clamp(Vec3A::splat(-RADIANCE_CEILING), Vec3A::splat(RADIANCE_CEILING))
}

/// Where a ray met a surface, as shading sees it: the direction it arrived along, the
/// hit, its material and the ray's depth (0 for a camera ray).
#[derive(Clone, Copy)]
struct Vertex<'a> {
    d: Vec3A,
    hit: &'a SurfaceHit,
    material: &'a Material,
    depth: u32,
}

/// The light a hit sends back, split into the terms the passes need; the indirect
/// terms once per bounce limit the trace serves (zero for a limit the hit's depth
/// has reached).
#[derive(Debug, Clone, Copy)]
struct Shaded<const N: usize> {
    ambient: Vec3A,
    diffuse: Vec3A,
    specular: Vec3A,
    reflection: [Vec3A; N],
    transmission: [Vec3A; N],
    normal: Vec3A,
    shadow: f32,
}

impl<const N: usize> Shaded<N> {
    #[inline]
    fn direct(&self) -> Vec3A {
        self.ambient + self.diffuse + self.specular
    }

    /// The colour under bounce limit `limit` (an index into the trace's limits).
    #[inline]
    fn total(&self, limit: usize) -> Vec3A {
        self.direct() + self.reflection[limit] + self.transmission[limit]
    }
}

/// Rec. 709 luminance, which weighs lights in the shadow pass.
#[inline]
fn luminance(c: Vec3A) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The refracted direction for unit incident `d` at unit normal `n` facing against `d`,
/// with `eta = η_incident / η_transmitted`; `None` on total internal reflection.
/// The seed's formula: `T = [η(N·I) − √(1 − η²·sin²θ)]·N − η·I`, I = −d, with
/// `sin²θ = |N × I|²` rather than `1 − (N·I)²`: near grazing the subtraction keeps
/// only a few digits, and η² (10⁶ for an IOR of 10³) turns them into random total
/// internal reflection, i.e. black speckles.
#[inline]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let i = -d;
    let cos_i = n.dot(i);
    let sin2_i = n.cross(i).length_squared().min(1.0);
    let radicand = 1.0 - eta * eta * sin2_i;
    if radicand < 0.0 {
        return None;
    }
    Some(((eta * cos_i - radicand.sqrt()) * n - eta * i).normalize_or(d))
}

/// The Phong/Blinn highlight term `cos^exponent`. The cosine is clamped to [0, 1]:
/// rounding can leave it a few ulps above 1, which an exponent of 10⁸ would raise to
/// 10²¹. `libm`'s `powf`, not glibc's: glibc runs another `powf` on CPUs with FMA, which
/// rounds some inputs differently, and the image must not depend on the CPU.
#[inline]
pub fn highlight_power(cos: f32, exponent: f32) -> f32 {
    libm::powf(cos.clamp(0.0, 1.0), exponent)
}

/// The mirror direction of `d` about `n` (either orientation of `n`).
#[inline]
pub fn reflect(d: Vec3A, n: Vec3A) -> Vec3A {
    d - 2.0 * d.dot(n) * n
}

/// What one camera sample's recursion carries: the bounce limits it serves, each
/// one's ray count, and the worker's hints.
struct Tally<'h, const N: usize> {
    limits: [u32; N],
    /// The largest limit: how deep the trace goes.
    deepest: u32,
    /// Per limit, the rays its own render would trace: those at depths up to it.
    rays: [u32; N],
    hints: &'h mut OccluderHints,
}

impl<const N: usize> Tally<'_, N> {
    /// Counts a ray traced at recursion depth `depth` for every limit that reaches it.
    #[inline]
    fn count(&mut self, depth: u32) {
        for (rays, &limit) in self.rays.iter_mut().zip(&self.limits) {
            *rays += u32::from(depth <= limit);
        }
    }
}

/// Traces rays through a [`World`] under [`RenderSettings`].
pub struct Integrator<'a> {
    world: &'a World,
    settings: RenderSettings,
    passes: PassSet,
}

impl<'a> Integrator<'a> {
    /// An integrator filling `passes`.
    pub fn new(world: &'a World, settings: RenderSettings, passes: PassSet) -> Self {
        Integrator { world, settings, passes }
    }

    /// The camera ray for image point `(x, y)` in `[0, 1]²`, with every pass.
    pub fn sample(&self, x: f32, y: f32) -> Sample {
        self.sample_with(x, y, &mut self.hints())
    }

    /// Occluder hints for this world's lights, for a worker to pass to
    /// [`Integrator::sample_with`].
    pub fn hints(&self) -> OccluderHints {
        OccluderHints::new(self.world.lights.len())
    }

    /// [`Integrator::sample`] with the occluder hints a worker keeps from pixel to pixel
    /// (they only save work: the sample is the same with any hints).
    pub fn sample_with(&self, x: f32, y: f32, hints: &mut OccluderHints) -> Sample {
        let (ray, t_min) = self.camera_ray(x, y);
        self.sample_hit(&ray, self.world.intersect(&ray, t_min, f32::INFINITY), hints)
    }

    /// The world it traces.
    pub fn world(&self) -> &'a World {
        self.world
    }

    /// The camera ray through image point `(x, y)` and the distance it starts at (the
    /// same for every ray of a camera).
    #[inline]
    pub fn camera_ray(&self, x: f32, y: f32) -> (Ray, f32) {
        self.world.camera.generate(x, y)
    }

    /// [`Integrator::sample_with`] for the camera ray `ray` whose first hit, as
    /// [`World::intersect`] finds it, is `hit` (traced by the caller, e.g. in a
    /// packet with its neighbours).
    // Inlined into its two callers: as a call, its sample came back through a copy (a
    // `memcpy` call per camera ray) besides the call itself. One thread, callgrind:
    // bench-seed −1.5 %, the 800 × 800 gem −1.0 % and bars −0.9 % instructions.
    #[inline(always)]
    pub fn sample_hit(&self, ray: &Ray, hit: Option<SurfaceHit>, hints: &mut OccluderHints) -> Sample {
        // The first limit's sample as built, not copied field by field out of it.
        self.sample_hit_shared(ray, hit, hints, [self.settings.bounces]).sample
    }

    /// [`Integrator::sample_hit`] once for each bounce limit of `limits` (any order,
    /// repeats allowed; the settings' `bounces` is not used), from one trace as deep as
    /// the largest: [`SharedSample::limit`]`(i)` has the bits, ray count included, that a
    /// render with `bounces = limits[i]` gives.
    #[inline(always)]
    pub fn sample_hit_shared<const N: usize>(
        &self,
        ray: &Ray,
        hit: Option<SurfaceHit>,
        hints: &mut OccluderHints,
        limits: [u32; N],
    ) -> SharedSample<N> {
        // At least one limit: the first is the sample's (a compile-time check).
        const { assert!(N > 0, "a shared trace serves at least one bounce limit") };
        let ray = *ray;
        let deepest = limits.iter().copied().max().unwrap_or(0);
        let mut rays = Tally { limits, deepest, rays: [1; N], hints };
        let Some(hit) = hit else {
            let background = self.world.background;
            let sample =
                Sample { beauty: background, background, depth: DEPTH_BACKGROUND, rays: 1, ..Sample::default() };
            let (beauty, zero) = ([background; N], [Vec3A::ZERO; N]);
            return SharedSample { sample, beauty, reflection: zero, transmission: zero, rays: [1; N] };
        };
        let shaded = self.shade(&ray, &hit, 0, 1.0, &mut rays);
        let material = &self.world.materials[hit.material as usize];
        // Ids only when asked for: a lookup per camera ray otherwise wasted.
        let ids = self.passes.contains(Aov::CryptoObject) || self.passes.contains(Aov::CryptoMaterial);
        let id = |table: &[u32], i: u32| if ids { table.get(i as usize).copied().unwrap_or_default() } else { 0 };
        let sample = Sample {
            beauty: shaded.total(0),
            coverage: 1.0,
            background: Vec3A::ZERO,
            direct: shaded.direct(),
            reflection: shaded.reflection[0],
            transmission: shaded.transmission[0],
            diffuse_direct: shaded.diffuse,
            specular_direct: shaded.specular,
            albedo: material.diffuse.into(),
            shadow: shaded.shadow,
            normal: shaded.normal,
            depth: hit.t,
            // In f64: the hit is camera-relative, the camera may be far from the origin.
            position: (self.world.origin + hit.point.as_dvec3()).as_vec3a(),
            object_id: id(&self.world.object_ids, hit.object),
            material_id: id(&self.world.material_ids, hit.material),
            rays: rays.rays[0],
        };
        SharedSample {
            sample,
            beauty: std::array::from_fn(|i| shaded.total(i)),
            reflection: shaded.reflection,
            transmission: shaded.transmission,
            rays: rays.rays,
        }
    }

    /// The colour seen along a secondary ray, per bounce limit; `skip_triangles` when
    /// it cannot meet a triangle ([`crate::world::SurfaceHit::leaves_every_triangle`]).
    #[inline]
    fn radiance<const N: usize>(
        &self,
        ray: &Ray,
        skip_triangles: bool,
        depth: u32,
        weight: f32,
        rays: &mut Tally<'_, N>,
    ) -> [Vec3A; N] {
        rays.count(depth);
        match self.world.intersect_skipping(ray, 0.0, f32::INFINITY, skip_triangles) {
            Some(hit) => {
                let shaded = self.shade(ray, &hit, depth, weight, rays);
                std::array::from_fn(|i| saturate(shaded.total(i)))
            }
            None => [self.world.background; N],
        }
    }

    fn shade<const N: usize>(
        &self,
        ray: &Ray,
        hit: &SurfaceHit,
        depth: u32,
        weight: f32,
        rays: &mut Tally<'_, N>,
    ) -> Shaded<N> {
        let m = &self.world.materials[hit.material as usize];
        let d = ray.dir;
        let n = if self.settings.shade_back && d.dot(hit.normal) > 0.0 { -hit.normal } else { hit.normal };
        let mut out = Shaded {
            ambient: Vec3A::from(m.diffuse) * self.world.ambient,
            diffuse: Vec3A::ZERO,
            specular: Vec3A::ZERO,
            reflection: [Vec3A::ZERO; N],
            transmission: [Vec3A::ZERO; N],
            normal: n,
            shadow: 0.0,
        };
        let at = Vertex { d, hit, material: m, depth };
        self.add_direct(&mut out, &at, rays);
        if depth < rays.deepest {
            self.add_indirect(&mut out, &at, weight, rays);
        }
        out
    }

    /// Diffuse and specular light from every light that reaches the hit of `at` (and
    /// the shadow fraction of a primary hit), with the shading normal `out.normal`.
    fn add_direct<const N: usize>(&self, out: &mut Shaded<N>, at: &Vertex<'_>, rays: &mut Tally<'_, N>) {
        let Vertex { d, hit, material: m, depth } = *at;
        let s = &self.settings;
        let (kd, ks): (Vec3A, Vec3A) = (m.diffuse.into(), m.specular.into());
        let n = out.normal;
        let v = -d;
        let primary = depth == 0 && self.passes.needs_breakdown();
        let (mut facing_weight, mut visible_weight) = (0.0f32, 0.0f32);
        let has_specular = ks != Vec3A::ZERO;
        for (light_index, light) in self.world.lights.iter().enumerate() {
            let Some(inc) = light.illuminate(hit.point) else { continue };
            let l = inc.to_light;
            let n_dot_l = n.dot(l);
            if !(n_dot_l > 0.0) {
                continue;
            }
            let light_weight = if primary { luminance(inc.color) * n_dot_l } else { 0.0 };
            facing_weight += light_weight;
            if s.shadows {
                // Into a closed surface's volume: blocked by the surface itself.
                if hit.enters_enclosure(l) {
                    continue;
                }
                rays.count(depth);
                let shadow_ray = spawn_ray(hit.point, hit.normal, l);
                let hint = rays.hints.slot(light_index, depth);
                if self.world.occluded_skipping(&shadow_ray, 0.0, inc.distance, hint, hit.leaves_every_triangle(l)) {
                    continue;
                }
            }
            visible_weight += light_weight;
            out.diffuse += kd * n_dot_l * inc.color;
            if has_specular {
                let highlight = match s.specular {
                    SpecularModel::Phong => v.dot(2.0 * n_dot_l * n - l),
                    SpecularModel::Blinn => n.dot((l + v).normalize_or_zero()),
                };
                out.specular += ks * highlight_power(highlight, m.exponent) * inc.color;
            }
        }
        if facing_weight > 0.0 {
            out.shadow = (1.0 - visible_weight / facing_weight).clamp(0.0, 1.0);
        }
    }

    /// The mirror reflection and the refraction at `at` of a path of weight `weight`,
    /// each traced while its weight stays above the cut-off, and kept for the limits
    /// deeper than its depth.
    fn add_indirect<const N: usize>(&self, out: &mut Shaded<N>, at: &Vertex<'_>, weight: f32, rays: &mut Tally<'_, N>) {
        let Vertex { d, hit, material: m, depth } = *at;
        let s = &self.settings;
        let limits = rays.limits;
        let reflective: Vec3 = m.reflective;
        let reflect_weight = weight * s.weight_norm.of(reflective);
        if reflective != Vec3::ZERO && reflect_weight >= s.weight {
            let r = spawn_ray(hit.point, hit.normal, reflect(d, hit.normal));
            let seen = self.radiance(&r, hit.leaves_every_triangle(r.dir), depth + 1, reflect_weight, rays);
            for ((term, seen), limit) in out.reflection.iter_mut().zip(seen).zip(limits) {
                if depth < limit {
                    *term = Vec3A::from(reflective) * seen;
                }
            }
        }
        let transparent: Vec3 = m.transparent;
        let transmit_weight = weight * s.weight_norm.of(transparent);
        if transparent != Vec3::ZERO && transmit_weight >= s.weight {
            // Inside or outside from the ray direction alone, whatever -shade_back did.
            let (n_t, eta) = if d.dot(hit.normal) < 0.0 { (hit.normal, 1.0 / m.ior) } else { (-hit.normal, m.ior) };
            if let Some(t_dir) = refract(d, n_t, eta) {
                let t_ray = spawn_ray(hit.point, hit.normal, t_dir);
                let seen = self.radiance(&t_ray, hit.leaves_every_triangle(t_dir), depth + 1, transmit_weight, rays);
                for ((term, seen), limit) in out.transmission.iter_mut().zip(seen).zip(limits) {
                    if depth < limit {
                        *term = Vec3A::from(transparent) * seen;
                    }
                }
            }
        }
    }
}
