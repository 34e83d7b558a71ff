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
/// ([`CameraPacket::trace`]), then each is shaded in turn.
pub(super) fn traced_packet(
    integrator: &Integrator<'_>,
    points: impl Iterator<Item = (f32, f32)>,
    tally: &mut BandTally,
    out: &mut [Sample; PACKET],
) -> usize {
    let n = tally.packet.trace(integrator, points);
    let CameraPacket { rays, hits } = &tally.packet;
    for ((ray, &hit), sample) in rays.iter().zip(hits).zip(out.iter_mut()).take(n) {
        // Shaded straight into its slot: a sample is a few hundred bytes, and going
        // through a local cost a copy (a `memcpy` call) per sample.
        *sample = integrator.sample_hit(ray, hit, &mut tally.hints);
        tally.rays += sample.rays as u64;
        tally.non_finite += u64::from(sample::sanitise(sample));
    }
    n
}

/// A packet of camera rays and their first hits.
pub(super) struct CameraPacket {
    pub(super) rays: [Ray; PACKET],
    pub(super) hits: [Option<SurfaceHit>; PACKET],
}

impl CameraPacket {
    pub(super) fn new() -> Self {
        CameraPacket { rays: [Ray::new(Vec3A::ZERO, Vec3A::Z); PACKET], hits: [None; PACKET] }
    }

    /// Fills the packet with the camera rays through up to [`PACKET`] image points and
    /// their first hits, traced as a packet ([`World::intersect_packet`]: the hits of
    /// single rays), and returns how many. Filled in place: returned by value, the
    /// two arrays (2 kB) were copied for every packet.
    ///
    /// [`World::intersect_packet`]: crate::world::World::intersect_packet
    pub(super) fn trace(&mut self, integrator: &Integrator<'_>, points: impl Iterator<Item = (f32, f32)>) -> usize {
        let (mut n, mut t_min) = (0, 0.0);
        for (ray, (u, v)) in self.rays.iter_mut().zip(points) {
            (*ray, t_min) = integrator.camera_ray(u, v);
            n += 1;
        }
        integrator.world().intersect_packet(&self.rays[..n], t_min, f32::INFINITY, &mut self.hits[..n]);
        n
    }
}

/// What a worker keeps while it fills one band: counts for the stats, and the shadow
/// occluder hints that carry from pixel to pixel.
pub(super) struct BandTally {
    pub(super) rays: u64,
    pub(super) non_finite: u64,
    pub(super) hints: OccluderHints,
    /// The packet being traced, kept across the band's packets.
    pub(super) packet: CameraPacket,
}

impl BandTally {
    pub(super) fn new(integrator: &Integrator<'_>) -> Self {
        BandTally { rays: 0, non_finite: 0, hints: integrator.hints(), packet: CameraPacket::new() }
    }
}
