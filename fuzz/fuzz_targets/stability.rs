//! Generated polyhedron + μ + face triple (+ optional plane normal) → stability; every
//! stable result is re-checked from the raw 3-D geometry.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|input: grasp_fuzz::StabilityInput| {
    grasp_fuzz::check_stability(&input);
});
