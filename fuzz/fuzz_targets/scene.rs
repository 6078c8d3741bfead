//! Scene text, parsed both as TOML and as JSON → `SceneFile` → `Scene::resolve` (built-in
//! source: the only file it can read is the compiled-in URDF, never the disk).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        grasp_fuzz::check_scene(text);
    }
});
