//! Scene texts the tests write out.

use crate::paths::asset;

/// A cheap batch template: the shipped 15-joint robot (absolute URDF path), a 5 × 6 × 6 cm
/// box whose frame is on the top of a table, μ 0.5, and small search and iteration limits.
/// The object of a batch item replaces the box.
pub fn table_template_toml() -> String {
    format!(
        "[robot]\nurdf = {:?}\n\
         [object]\nbox = [0.05, 0.06, 0.06]\npose = {{ position = [0.30, 0.62, 0.451] }}\nmu = 0.5\n\
         [[obstacles]]\nname = \"table\"\nbox = [1.0, 0.7, 0.45]\n\
         pose = {{ position = [0.30, 0.65, 0.225] }}\n\
         [settings.search]\nmax_candidates = 4\nmax_triples = 2\nmax_planes = 2\n\
         [settings.feasibility]\nmax_iterations = 100\n",
        asset("robots/puma560_salisbury.urdf").display().to_string()
    )
}
