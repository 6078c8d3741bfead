//! OBJ bytes → `Polyhedron`: an error is fine; a polyhedron must satisfy its invariants.
#![no_main]

use grasp_core::{MeshSettings, Polyhedron};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(poly) = Polyhedron::from_obj_bytes(data, "fuzz.obj", &MeshSettings::default()) {
        grasp_fuzz::check_polyhedron(&poly);
    }
});
