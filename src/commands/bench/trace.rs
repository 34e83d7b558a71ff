//! Timed tracing of a ray file against a mesh: build once (timed apart), one warm-up
//! pass, then the median of the timed passes.
//!
//! Rays go to rayon in fixed chunks whose counts and distance sums are added in chunk
//! order, so the checksum is the same for any thread count.

use super::rayfile;
use crate::accel::{BvhStats, PACKET, Triangles};
use crate::error::{Error, Result};
use crate::geometry::{Ray, Triangle};
use crate::render::{CAMERA_TILE, band_tiles};
use glam::DVec3;
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

/// Rays per work item: large enough to amortise scheduling, small enough to balance
/// (a multiple of [`PACKET`], so packets never straddle two items).
const CHUNK: usize = 4096;
/// Timed passes by default (the median is reported).
pub const PASSES: usize = 5;

/// What a benchmark run measured.
#[derive(Debug, Clone)]
pub struct Report {
    /// The ray file.
    pub rays_file: std::path::PathBuf,
    /// Triangles in the mesh (zero-area ones dropped).
    pub triangles: usize,
    /// Rays traced per pass.
    pub rays: usize,
    /// Any-hit (`true`) or closest-hit queries.
    pub occluded: bool,
    /// Traced in packets.
    pub packets: bool,
    /// The image width whose 4 × 4 tiles the packets were, if they were tiles.
    pub tiles: Option<usize>,
    /// Worker threads.
    pub threads: usize,
    /// Seconds to load the OBJ (parse and drop zero-area triangles).
    pub load_seconds: f64,
    /// Seconds to build the BVH and pack the triangles.
    pub build_seconds: f64,
    /// The tree, if one was built.
    pub bvh: Option<BvhStats>,
    /// Bytes of the traced form: tree nodes, triangle blocks and their slot → input map.
    pub accel_bytes: usize,
    /// CPU seconds of the build, all threads (see [`cpu_seconds`]).
    pub build_cpu_seconds: f64,
    /// Seconds of each timed pass.
    pub pass_seconds: Vec<f64>,
    /// CPU seconds of each timed pass, all threads.
    pub pass_cpu_seconds: Vec<f64>,
    /// Rays that hit (closest) or are blocked (any-hit).
    pub hits: u64,
    /// Σ t over the closest hits (0 for any-hit).
    pub sum_t: f64,
}

/// The median of `values` (NaN for none).
fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN)
}

/// CPU time of this process so far, all threads, from Linux's per-thread scheduler
/// statistics (`/proc/self/task/*/schedstat`, nanoseconds); 0 where they are missing.
/// On a machine shared with other work the wall clock measures the neighbours too;
/// the CPU time much less so (only through caches and memory bandwidth).
pub fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return 0.0 };
    let nanos: u64 = tasks
        .flatten()
        .filter_map(|task| std::fs::read_to_string(task.path().join("schedstat")).ok())
        .filter_map(|stat| stat.split_whitespace().next()?.parse::<u64>().ok())
        .sum();
    nanos as f64 * 1e-9
}

impl Report {
    /// Median seconds per pass.
    pub fn median_seconds(&self) -> f64 {
        median(&self.pass_seconds)
    }

    /// Median CPU seconds per pass.
    pub fn median_cpu_seconds(&self) -> f64 {
        median(&self.pass_cpu_seconds)
    }

    /// Million rays per second of the median pass.
    pub fn mrays_per_second(&self) -> f64 {
        self.rays as f64 / self.median_seconds() / 1e6
    }
}

/// Indexed triangles (`vertices`, and three vertex indices each) in f32, the same
/// rounding the renderer uses, without the zero-area ones that no watertight test can
/// hit: a loaded OBJ's or a generated mesh's.
pub fn f32_triangles(vertices: &[DVec3], triangles: &[[u32; 3]]) -> Vec<Triangle> {
    triangles
        .par_iter()
        .map(|t| Triangle { v: t.map(|i| vertices[i as usize].as_vec3a()) })
        .filter(|t| t.normal().length_squared() > 0.0)
        .collect()
}

/// The mesh's triangles in f32 (the same rounding the renderer uses), dropping the
/// zero-area ones that no watertight test can hit.
pub fn load_triangles(path: &Path) -> Result<Vec<Triangle>> {
    let mesh = crate::scene::obj::load(path, &crate::scene::limits::DEFAULT_LIMITS)?;
    let triangles = f32_triangles(&mesh.vertices, &mesh.triangles);
    if triangles.is_empty() {
        return Err(Error::io(path, std::io::Error::other("the mesh has no triangle with an area")));
    }
    Ok(triangles)
}

/// What to trace: the ray files and the queries (closest hit `false`, any hit `true`),
/// each file with each query.
pub struct Plan<'a> {
    /// Ray files.
    pub rays: &'a [std::path::PathBuf],
    /// Queries.
    pub queries: &'a [bool],
    /// Worker threads.
    pub threads: usize,
    /// Timed passes per file and query.
    pub passes: usize,
    /// Trace consecutive rays of the file in packets of [`PACKET`].
    pub packets: bool,
    /// Packets are the camera tiles of an image this wide instead of consecutive rays.
    pub tiles: Option<usize>,
}

/// Loads `mesh_path` and builds its BVH once, then traces the plan: one report per ray
/// file and query, in that order.
pub fn run(mesh_path: &Path, plan: &Plan<'_>) -> Result<Vec<Report>> {
    let threads = plan.threads;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::usage("--threads", format!("cannot start {threads} threads: {e}")))?;
    pool.install(|| {
        let start = Instant::now();
        let triangles = load_triangles(mesh_path)?;
        let load_seconds = start.elapsed().as_secs_f64();
        let (start, cpu) = (Instant::now(), cpu_seconds());
        let set = Triangles::new(&triangles)
            .map_err(|_| Error::io(mesh_path, std::io::Error::other("too many triangles for one BVH")))?;
        let build_seconds = start.elapsed().as_secs_f64();
        let build_cpu_seconds = cpu_seconds() - cpu;
        let mut reports = Vec::new();
        for rays_file in plan.rays {
            let mut rays = rayfile::read(rays_file)?;
            if let Some(width) = plan.tiles {
                rays = in_tiles(&rays, width).ok_or_else(|| {
                    Error::usage("--tiles", format!("{} rays are not whole rows {width} wide", rays.len()))
                })?;
            }
            for &occluded in plan.queries {
                let (hits, sum_t) = trace_with(&set, &rays, occluded, plan.packets);
                let (mut pass_seconds, mut pass_cpu_seconds) = (Vec::new(), Vec::new());
                for _ in 0..plan.passes {
                    let (start, cpu) = (Instant::now(), cpu_seconds());
                    std::hint::black_box(trace_with(&set, &rays, occluded, plan.packets));
                    pass_seconds.push(start.elapsed().as_secs_f64());
                    pass_cpu_seconds.push(cpu_seconds() - cpu);
                }
                reports.push(Report {
                    rays_file: rays_file.clone(),
                    triangles: triangles.len(),
                    rays: rays.len(),
                    occluded,
                    packets: plan.packets,
                    tiles: plan.tiles,
                    threads,
                    load_seconds,
                    build_seconds,
                    build_cpu_seconds,
                    bvh: set.stats(),
                    accel_bytes: set.memory_bytes(),
                    pass_seconds,
                    pass_cpu_seconds,
                    hits,
                    sum_t,
                });
            }
        }
        Ok(reports)
    })
}

/// `rays`, the rows of an image `width` wide, reordered tile by tile as renders trace
/// camera rays ([`band_tiles`] of bands [`CAMERA_TILE`] high), so that consecutive
/// packets are tiles; `None` unless the rays are whole rows.
pub fn in_tiles(rays: &[Ray], width: usize) -> Option<Vec<Ray>> {
    if width == 0 || !rays.len().is_multiple_of(width) {
        return None;
    }
    let (rows, image_width) = (CAMERA_TILE[1] as usize, u32::try_from(width).ok()?);
    let height = rays.len() / width;
    let mut tiled = Vec::with_capacity(rays.len());
    for top in (0..height).step_by(rows) {
        let band_rows = rows.min(height - top) as u32;
        for tile in band_tiles(image_width, band_rows) {
            tiled.extend(tile.map(|(x, r)| rays[(top + r as usize) * width + x as usize]));
        }
    }
    Some(tiled)
}

/// One pass, ray by ray or in packets of consecutive rays.
pub fn trace_with(set: &Triangles, rays: &[Ray], occluded: bool, packets: bool) -> (u64, f64) {
    if packets { trace_packets(set, rays, occluded) } else { trace_all(set, rays, occluded) }
}

/// One pass in packets of [`PACKET`] consecutive rays: the same figures as [`trace_all`].
pub fn trace_packets(set: &Triangles, rays: &[Ray], occluded: bool) -> (u64, f64) {
    let per_chunk: Vec<(u64, f64)> = rays
        .par_chunks(CHUNK)
        .map(|chunk| {
            let (mut hits, mut sum) = (0u64, 0.0f64);
            for packet in chunk.chunks(PACKET) {
                if occluded {
                    let mut blocked = [false; PACKET];
                    set.occluded_packet(packet, 0.0, f32::INFINITY, &mut blocked);
                    hits += blocked[..packet.len()].iter().filter(|b| **b).count() as u64;
                } else {
                    let mut found = [None; PACKET];
                    set.closest_packet(packet, 0.0, f32::INFINITY, &mut found);
                    for h in found[..packet.len()].iter().flatten() {
                        hits += 1;
                        sum += h.hit.t as f64;
                    }
                }
            }
            (hits, sum)
        })
        .collect();
    per_chunk.iter().fold((0, 0.0), |(h, s), (ch, cs)| (h + ch, s + cs))
}

/// One pass: the number of hits and Σ t (f64, summed per chunk then in chunk order).
pub fn trace_all(set: &Triangles, rays: &[Ray], occluded: bool) -> (u64, f64) {
    let per_chunk: Vec<(u64, f64)> = rays
        .par_chunks(CHUNK)
        .map(|chunk| {
            let (mut hits, mut sum) = (0u64, 0.0f64);
            for ray in chunk {
                if occluded {
                    hits += set.occluded(ray, 0.0, f32::INFINITY) as u64;
                } else if let Some(h) = set.closest(ray, 0.0, f32::INFINITY) {
                    hits += 1;
                    sum += h.hit.t as f64;
                }
            }
            (hits, sum)
        })
        .collect();
    per_chunk.iter().fold((0, 0.0), |(h, s), (ch, cs)| (h + ch, s + cs))
}

/// The report as one JSON object (no dependency needed for this little).
pub fn to_json(report: &Report, mesh: &Path) -> String {
    let bvh = report.bvh.map_or("null".to_string(), |s| {
        format!(r#"{{"nodes":{},"leaves":{},"depth":{},"bytes":{}}}"#, s.nodes, s.leaves, s.depth, s.bytes)
    });
    let passes: Vec<String> = report.pass_seconds.iter().map(|s| format!("{s:.6}")).collect();
    format!(
        r#"{{"mesh":{:?},"rays_file":{:?},"packets":{},"tiles":{},"query":"{}","triangles":{},"rays":{},"threads":{},"load_seconds":{:.6},"build_seconds":{:.6},"build_cpu_seconds":{:.6},"bvh":{},"bvh_bytes":{},"pass_seconds":[{}],"median_seconds":{:.6},"median_cpu_seconds":{:.6},"mrays_per_second":{:.3},"hits":{},"sum_t":{:.6}}}"#,
        mesh.display().to_string(),
        report.rays_file.display().to_string(),
        report.packets,
        report.tiles.map_or("null".to_string(), |width| width.to_string()),
        if report.occluded { "occluded" } else { "closest" },
        report.triangles,
        report.rays,
        report.threads,
        report.load_seconds,
        report.build_seconds,
        report.build_cpu_seconds,
        bvh,
        report.accel_bytes,
        passes.join(","),
        report.median_seconds(),
        report.median_cpu_seconds(),
        report.mrays_per_second(),
        report.hits,
        report.sum_t
    )
}
