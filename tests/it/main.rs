//! The integration tests: one binary, a small harness, one module per concern.

mod harness;

mod adaptive;
mod antialias;
mod atomic;
mod bad_input;
mod bounce_sweeps;
mod bvh;
mod compositing;
mod confinement;
mod course_cli;
mod course_reference;
mod determinism;
mod enclosure;
mod engines;
mod farm;
mod fuzz_props;
mod golden;
mod interop;
mod jobs;
mod metadata;
mod passes;
mod projection;
mod readme;
mod scene_model;
mod shared_bounces;
mod slurm;
mod streaming;
mod stress;
mod tiles;
mod tradeoff;
