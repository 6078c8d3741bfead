//! URDF text → `RobotModel` (then forward kinematics and the collision checker on it).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        grasp_fuzz::check_urdf(text);
    }
});
