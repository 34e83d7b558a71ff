//! Camera rays traced a packet at a time and shaded one by one: what every
//! fixed-count path does with its image points.

use crate::accel::PACKET;
use crate::film::sample::{self, Sample};
use crate::geometry::Ray;
use crate::integrator::{Integrator, OccluderHints};
use crate::world::SurfaceHit;
use glam::Vec3A;

/// The camera samples at up to [`PACKET`] image points, into `out` (returns how
/// many), with non-finite values set to 0 (`tally` gathers their rays and how many had
/// to be sanitised): their camera rays go through the scene as a packet
/// ([`camera_packet`]), then each is shaded in turn.
pub(super) fn traced_packet(
    integrator: &Integrator<'_>,
    points: impl Iterator<Item = (f32, f32)>,
    tally: &mut BandTally,
    out: &mut [Sample; PACKET],
) -> usize {
    let (rays, hits, n) = camera_packet(integrator, points);
    for ((ray, hit), sample) in rays.iter().zip(hits).zip(out.iter_mut()).take(n) {
        let raw = integrator.sample_hit(ray, hit, &mut tally.hints);
        tally.rays += raw.rays as u64;
        *sample = finite(raw, &mut tally.non_finite);
    }
    n
}

/// The camera rays through up to [`PACKET`] image points and their first hits, traced
/// as a packet ([`World::intersect_packet`]: the hits of single rays), and how many.
pub(super) fn camera_packet(
    integrator: &Integrator<'_>,
    points: impl Iterator<Item = (f32, f32)>,
) -> ([Ray; PACKET], [Option<SurfaceHit>; PACKET], usize) {
    let mut rays = [Ray::new(Vec3A::ZERO, Vec3A::Z); PACKET];
    let (mut n, mut t_min) = (0, 0.0);
    for (ray, (u, v)) in rays.iter_mut().zip(points) {
        (*ray, t_min) = integrator.camera_ray(u, v);
        n += 1;
    }
    let mut hits = [None; PACKET];
    integrator.world().intersect_packet(&rays[..n], t_min, f32::INFINITY, &mut hits[..n]);
    (rays, hits, n)
}

/// `raw` with NaN and ±∞ set to 0, counted in `non_finite`.
#[inline]
pub(super) fn finite(raw: Sample, non_finite: &mut u64) -> Sample {
    if sample::is_finite(&raw) {
        raw
    } else {
        *non_finite += 1;
        sample::sanitised(&raw)
    }
}

/// What a worker keeps while it fills one band: counts for the stats, and the shadow
/// occluder hints that carry from pixel to pixel.
pub(super) struct BandTally {
    pub(super) rays: u64,
    pub(super) non_finite: u64,
    pub(super) hints: OccluderHints,
}

impl BandTally {
    pub(super) fn new(integrator: &Integrator<'_>) -> Self {
        BandTally { rays: 0, non_finite: 0, hints: integrator.hints() }
    }
}
