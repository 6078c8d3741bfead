//! The 10⁶-triangle bad-input class (README "Scale limits"): meshes generated at test time
//! into a temp dir (a 50 MB file is never committed). A finely tessellated box succeeds (6
//! merged faces); a 10⁶-face ellipsoid is refused by the ranking with a non-zero exit and
//! one line naming the limit (and, through `grasp plan`, the file). Peak memory of the
//! child is sampled from `/proc/<pid>/status`; nothing is timed.

use std::process::Stdio;

use grasp_testkit::meshes::{noisy_ellipsoid, tessellated_box, write_binary_stl};
use grasp_testkit::{Cli, ScratchDir, asset};

/// The README's bound for loading and merging, per input triangle, plus a fixed base.
const BYTES_PER_TRIANGLE: u64 = 1000;
const BASE_BYTES: u64 = 64 << 20;

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    peak_kb: u64,
}

/// Runs `grasp args…`, sampling the child's peak RSS (VmHWM) until it exits.
fn grasp(args: &[&str]) -> Run {
    let mut child = Cli::new(env!("CARGO_BIN_EXE_grasp"))
        .args(args)
        .into_command()
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs grasp");
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0;
    // Drain the pipes on threads so that a large output cannot block the child.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).unwrap();
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).unwrap();
        s
    });
    let status = loop {
        let kb = std::fs::read_to_string(&status_file).ok().and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("VmHWM"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        });
        peak_kb = peak_kb.max(kb.unwrap_or(0));
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    Run {
        code: status.code(),
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
        peak_kb,
    }
}

fn assert_memory(run: &Run, triangles: usize, what: &str) {
    let bound_kb = (BASE_BYTES + BYTES_PER_TRIANGLE * triangles as u64) / 1024;
    eprintln!(
        "{what}: peak RSS {} MB (bound {} MB)",
        run.peak_kb / 1024,
        bound_kb / 1024
    );
    assert!(
        run.peak_kb <= bound_kb,
        "{what}: peak {} kB > {bound_kb} kB",
        run.peak_kb
    );
}

#[test]
fn million_triangle_box_succeeds_with_six_faces() {
    let dir = ScratchDir::new("scale-cli-box");
    let (v, t) = tessellated_box(289, [0.05, 0.07, 0.06]);
    assert!(t.len() >= 1_000_000);
    let stl = dir.join("fine_box.stl");
    write_binary_stl(&stl, &v, &t).unwrap();
    let stl_s = stl.to_str().unwrap();
    let run = grasp(&["faces", stl_s]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    // One line per merged face after a header: the 6 box sides.
    let rows = run
        .stdout
        .lines()
        .filter(|l| {
            l.trim_start()
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
        })
        .count();
    assert_eq!(rows, 6, "{}", run.stdout);
    assert_memory(&run, t.len(), "grasp faces (10⁶-triangle box)");
    let run = grasp(&["rank", stl_s, "--mu", "0.5", "--top", "3"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert_memory(&run, t.len(), "grasp rank (10⁶-triangle box)");
}

#[test]
fn million_face_ellipsoid_is_refused_in_one_line_naming_file_and_limit() {
    let dir = ScratchDir::new("scale-cli-ellipsoid");
    let (v, t) = noisy_ellipsoid(1000, 501, [0.04, 0.03, 0.05]);
    assert_eq!(t.len(), 1_000_000);
    let stl = dir.join("fine_ellipsoid.stl");
    write_binary_stl(&stl, &v, &t).unwrap();
    let stl_s = stl.to_str().unwrap();
    // `grasp plan` on a scene with this object: the file and the limit are named. The planar
    // approximation merges the 10⁶ triangles into far fewer facets (well under the default
    // limit of 10⁵), so the scene sets a limit below its facet count.
    let urdf = asset("robots/puma560_salisbury.urdf");
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        format!(
            "[robot]\nurdf = {:?}\n[object]\nmesh = {:?}\npose = {{ position = [0.30, 0.55, 0.50] }}\nmu = 0.5\n[settings.search]\nmax_faces = 64\n",
            urdf.display(),
            stl.display()
        ),
    )
    .unwrap();
    let json = dir.join("report.json");
    let run = grasp(&[
        "plan",
        scene.to_str().unwrap(),
        "--no-mcap",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_ne!(run.code, Some(0));
    assert!(run.code.is_some(), "killed by a signal: {}", run.stderr);
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{}", run.stderr);
    assert!(
        lines[0].starts_with("error: ")
            && lines[0].contains("fine_ellipsoid.stl")
            && lines[0].contains("64")
            && lines[0].contains("max_faces"),
        "{}",
        lines[0]
    );
    assert!(!run.stderr.contains("panicked"));
    assert!(!json.exists(), "no report is written");
    assert_memory(&run, t.len(), "grasp plan (10⁶-face ellipsoid)");
    // `grasp rank` on the mesh (no face limit of its own below the 10⁵ safety limit): it
    // ranks the approximated facets, within the same memory bound.
    let run = grasp(&["rank", stl_s, "--mu", "0.5", "--top", "3"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert!(!run.stderr.contains("panicked"));
    assert_memory(&run, t.len(), "grasp rank (10⁶-face ellipsoid)");
}
