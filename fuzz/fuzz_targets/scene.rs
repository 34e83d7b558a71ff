//! Fuzz target: scene loader (see `raytracer::scene::harness::scene`). A broken contract
//! (a panic inside, or a harness check failing) is a crash the fuzzer keeps.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Err(broken) = raytracer::scene::harness::scene(data) {
        panic!("contract broken: {broken}");
    }
});
