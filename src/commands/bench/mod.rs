//! `raytracer bench`: ray-throughput benchmarks over OBJ meshes (see issue 7).
//!
//! ```text
//! raytracer bench make-rays --mesh scenes/course/bunny_40k.obj --kind primary -o primary.bin
//! raytracer bench make-mesh --kind heightfield --triangles 1000000 -o hf1m.obj
//! raytracer bench rays --mesh scenes/course/bunny_40k.obj --rays primary.bin [--occluded] [--threads 2] [--json]
//! ```
//!
//! The ray files are raw little-endian f32 ([`rayfile`]) so that another tracer can
//! trace exactly the same rays and compare hit counts and Σ t.

pub mod make;
pub mod mesh;
pub mod rayfile;
pub mod trace;

use crate::error::{Error, Result};
use clap::Subcommand;
use make::RayKind;
use std::path::PathBuf;

/// The benchmark subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Trace a ray file against a mesh: build time, Mrays/s (median of 5 passes after a
    /// warm-up), hits and Σ t.
    Rays {
        /// The OBJ mesh.
        #[arg(long)]
        mesh: PathBuf,
        /// The ray file (six little-endian f32 per ray: ox oy oz dx dy dz); repeat it to
        /// trace several files against one build.
        #[arg(long, required = true)]
        rays: Vec<PathBuf>,
        /// Any-hit queries (shadow rays) instead of closest hits.
        #[arg(long, conflicts_with = "both")]
        occluded: bool,
        /// Both queries, closest hit then any hit, on every ray file.
        #[arg(long)]
        both: bool,
        /// Trace consecutive rays of the file in packets (16 at a time: a row strip of
        /// the primary camera).
        #[arg(long)]
        packets: bool,
        /// With --packets: the file holds the rows of an image this many pixels wide
        /// (the primary camera's: 1000), and each packet is one of its tiles of 4 × 4
        /// pixels, as renders trace camera rays.
        #[arg(long, value_name = "WIDTH", requires = "packets")]
        tiles: Option<usize>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// Timed passes (the median is reported; more make the best pass a steadier
        /// figure on a busy machine).
        #[arg(long, default_value_t = trace::PASSES)]
        passes: usize,
    },
    /// Write a ray file for a mesh: a 1000×1000 camera (`primary`) or random rays.
    MakeRays {
        /// The OBJ mesh.
        #[arg(long)]
        mesh: PathBuf,
        /// Which rays.
        #[arg(long, value_enum)]
        kind: RayKind,
        /// Number of random rays.
        #[arg(long, default_value_t = 1_000_000)]
        n: usize,
        /// Seed of the random rays.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The ray file to write.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
    },
    /// Write a big generated mesh as OBJ (height field, subdivided mesh, triangle soup,
    /// long thin triangles), for the scaling benchmarks.
    MakeMesh {
        /// Which mesh.
        #[arg(long, value_enum)]
        kind: mesh::MeshKind,
        /// At least this many triangles (a height field rounds up to 2n², a subdivided
        /// mesh to the input's count times a power of 4).
        #[arg(long, default_value_t = 1_000_000)]
        triangles: usize,
        /// The mesh that `subdivided` refines.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Seed of the noise and the scattering.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The OBJ file to write.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
    },
}

/// Most random rays one file may hold.
const MAX_RANDOM_RAYS: usize = 100_000_000;

/// Runs a benchmark subcommand.
pub fn run(command: BenchCommand) -> Result<()> {
    match command {
        BenchCommand::Rays { mesh, rays, occluded, both, packets, tiles, threads, json, passes } => {
            let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            if threads == 0 || passes == 0 {
                return Err(Error::usage("--threads/--passes", "must be at least 1"));
            }
            let queries: &[bool] = if both { &[false, true] } else { &[occluded] };
            let plan = trace::Plan { rays: &rays, queries, threads, passes, packets, tiles };
            for report in trace::run(&mesh, &plan)? {
                if json {
                    println!("{}", trace::to_json(&report, &mesh));
                } else {
                    print_report(&report, &mesh);
                }
            }
            Ok(())
        }
        BenchCommand::MakeRays { mesh, kind, n, seed, output } => {
            if kind == RayKind::Random && !(1..=MAX_RANDOM_RAYS).contains(&n) {
                return Err(Error::usage(format!("--n {n}"), format!("between 1 and {MAX_RANDOM_RAYS} rays")));
            }
            let triangles = trace::load_triangles(&mesh)?;
            let sphere = make::bounding_sphere(&triangles);
            let rays = match kind {
                RayKind::Primary => make::primary(sphere),
                RayKind::Random => make::random(sphere, n, seed),
            };
            rayfile::write(&output, &rays)?;
            println!("{}: {} {kind:?} rays for {}", output.display(), rays.len(), mesh.display());
            Ok(())
        }
        BenchCommand::MakeMesh { kind, triangles, from, seed, output } => {
            let from = from.as_deref().map(trace::load_triangles).transpose()?;
            let generated = mesh::generate(kind, triangles, seed, from.as_deref())?;
            mesh::write_obj(&output, &generated)?;
            let (v, t) = (generated.vertices.len(), generated.triangles.len());
            println!("{}: {kind:?}, {v} vertices, {t} triangles", output.display());
            Ok(())
        }
    }
}

fn print_report(report: &trace::Report, mesh: &std::path::Path) {
    let query = match (report.occluded, report.packets) {
        (false, false) => "closest hit",
        (false, true) if report.tiles.is_some() => "closest hit, packets of 4 × 4 pixels",
        (true, true) if report.tiles.is_some() => "occluded (any hit), packets of 4 × 4 pixels",
        (false, true) => "closest hit, packets",
        (true, false) => "occluded (any hit)",
        (true, true) => "occluded (any hit), packets",
    };
    println!("mesh: {} ({} triangles, loaded in {:.2} s)", mesh.display(), report.triangles, report.load_seconds);
    println!("rays: {} ({} rays), {query}, {} threads", report.rays_file.display(), report.rays, report.threads);
    match report.bvh {
        Some(s) => println!(
            "build: {:.2} ms ({} nodes, {} leaves, depth {}, {} KiB nodes, {:.1} bytes per triangle with the triangles)",
            report.build_seconds * 1e3,
            s.nodes,
            s.leaves,
            s.depth,
            s.bytes / 1024,
            report.accel_bytes as f64 / report.triangles as f64
        ),
        None => println!("build: {:.2} ms (no tree: few triangles)", report.build_seconds * 1e3),
    }
    let passes: Vec<String> = report.pass_seconds.iter().map(|s| format!("{:.1}", s * 1e3)).collect();
    println!("passes (ms): {}", passes.join(" "));
    println!("{:.2} Mrays/s (median of {})", report.mrays_per_second(), report.pass_seconds.len());
    println!("hits: {}", report.hits);
    if !report.occluded {
        println!("sum t: {:.3}", report.sum_t);
    }
}
