//! The integration tests: one binary, a small harness, one module per concern.

mod harness;

mod atomic;
mod bad_input;
mod fuzz_props;
mod bvh;
mod course_cli;
mod course_reference;
mod determinism;
mod interop;
mod jobs;
mod passes;
mod scene_model;
mod antialias;
mod stress;
mod tradeoff;
