//! Batch planning: many items (scene files, or object meshes in a shared scene template)
//! planned in parallel with rayon, one JSON line per item, resumable.
//!
//! Manifest forms (TOML, JSON by `.json`, JSON Lines by `.jsonl`; relative paths resolve
//! against the manifest's directory):
//!
//! ```toml
//! scenes = ["a.toml", { id = "b", scene = "b.toml" }]     # a list of scene files
//! ```
//! ```toml
//! template = "table.toml"        # or give --template; every item replaces its [object]
//! [[objects]]
//! mesh = "part.obj"              # id defaults to the file stem
//! pose = { position = [0.3, 0.62, 0.451] }   # optional: template's pose
//! mu = 0.4                       # optional: template's μ
//! faces = [0, 1, 4]              # optional: searched when absent
//! ```
//! A JSON manifest may also be a top-level array of items, and a JSON Lines manifest has one
//! item per line (`{"scene": …}` or `{"mesh": …}`). A directory stands for every `.obj` and
//! `.stl` file in it (sorted; ids are the file names), with the template given separately.
//!
//! The template's `object.faces` is dropped for mesh items (its indices belong to the
//! template's object); its `object.box` is replaced by the mesh.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::PlanError;
use crate::report::{PlanReport, PlanStatus};
use crate::scene::{PoseSpec, Scene, SceneFile, SceneSource, read_text};

/// A scene file item: a bare path, or a table with an explicit id.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum SceneItemSpec {
    /// `"path/to/scene.toml"` (id = the path as written).
    Path(PathBuf),
    /// `{ id = "…", scene = "…" }`.
    Table {
        /// Item id (default: the path as written).
        #[serde(default)]
        id: Option<String>,
        /// The scene file.
        scene: PathBuf,
    },
}

/// An object item: a mesh planned in the template scene.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectItemSpec {
    /// Item id (default: the mesh file stem).
    #[serde(default)]
    pub id: Option<String>,
    /// Mesh file (OBJ or STL) in the object's frame.
    pub mesh: PathBuf,
    /// Object pose (default: the template's).
    #[serde(default)]
    pub pose: Option<PoseSpec>,
    /// Friction coefficient (default: the template's).
    #[serde(default)]
    pub mu: Option<f64>,
    /// Face triple (default: searched).
    #[serde(default)]
    pub faces: Option<[usize; 3]>,
}

/// One line of a JSON Lines manifest or one element of a JSON array manifest.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
enum LineSpec {
    Object(ObjectItemSpec),
    Scene(SceneItemSpec),
}

/// A TOML / JSON manifest table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestTable {
    #[serde(default)]
    scenes: Vec<SceneItemSpec>,
    #[serde(default)]
    template: Option<PathBuf>,
    #[serde(default)]
    objects: Vec<ObjectItemSpec>,
}

/// A scene template for object items: the parsed scene file and where it came from.
#[derive(Debug, Clone)]
pub struct SceneTemplate {
    /// The scene as written.
    pub file: SceneFile,
    /// Where its relative paths point.
    pub source: SceneSource,
}

impl SceneTemplate {
    /// Reads a template scene file.
    pub fn load(path: &Path) -> Result<Self, PlanError> {
        Ok(Self {
            file: SceneFile::read(path)?,
            source: SceneSource::File(path.to_owned()),
        })
    }

    /// The scene for one mesh: the template with its object replaced.
    pub fn with_object(
        &self,
        mesh: &Path,
        pose: Option<&PoseSpec>,
        mu: Option<f64>,
        faces: Option<[usize; 3]>,
    ) -> Result<Scene, PlanError> {
        let mut file = self.file.clone();
        file.object.mesh = Some(mesh.to_owned());
        file.object.cuboid = None;
        file.object.faces = faces;
        if let Some(p) = pose {
            file.object.pose = p.clone();
        }
        if let Some(m) = mu {
            file.object.mu = m;
        }
        Scene::resolve(file, self.source.clone())
    }
}

#[derive(Debug, Clone)]
enum ItemKind {
    SceneFile(PathBuf),
    Scene(Arc<Scene>),
    Object {
        template: Arc<SceneTemplate>,
        spec: ObjectItemSpec,
    },
}

/// One unit of work.
#[derive(Debug, Clone)]
pub struct BatchItem {
    /// Unique id within the batch (the key `--resume` skips on).
    pub id: String,
    /// What is planned (scene or mesh path), as reported in the output line.
    pub source: String,
    kind: ItemKind,
}

impl BatchItem {
    /// A scene file, loaded when planned (a bad file is an error line, not a batch failure).
    pub fn scene_file(id: impl Into<String>, path: impl Into<PathBuf>) -> Self {
        let path = path.into();
        Self {
            id: id.into(),
            source: path.display().to_string(),
            kind: ItemKind::SceneFile(path),
        }
    }

    /// An already loaded scene.
    pub fn scene(id: impl Into<String>, scene: Arc<Scene>) -> Self {
        Self {
            id: id.into(),
            source: scene.source.display_name(),
            kind: ItemKind::Scene(scene),
        }
    }

    /// A mesh in a template scene (`spec.mesh` should be absolute or relative to the
    /// working directory; the id defaults to the file stem).
    pub fn object(template: Arc<SceneTemplate>, spec: ObjectItemSpec) -> Self {
        let id = spec.id.clone().unwrap_or_else(|| {
            spec.mesh.file_stem().map_or_else(
                || spec.mesh.display().to_string(),
                |s| s.to_string_lossy().into(),
            )
        });
        Self {
            id,
            source: spec.mesh.display().to_string(),
            kind: ItemKind::Object { template, spec },
        }
    }

    /// Builds the item's scene.
    pub fn load(&self) -> Result<Scene, PlanError> {
        match &self.kind {
            ItemKind::SceneFile(p) => Scene::load(p),
            ItemKind::Scene(s) => Ok((**s).clone()),
            ItemKind::Object { template, spec } => {
                template.with_object(&spec.mesh, spec.pose.as_ref(), spec.mu, spec.faces)
            }
        }
    }
}

pub use crate::error::error_chain;

/// Reads a manifest (file or mesh directory) into items. `template` overrides (or
/// supplies) the manifest's `template`; it is required for mesh items. Ids must be unique.
pub fn load_manifest(path: &Path, template: Option<&Path>) -> Result<Vec<BatchItem>, PlanError> {
    let name = path.display().to_string();
    let invalid = |field: &str, reason: String| PlanError::InvalidScene {
        field: format!("{name}: {field}"),
        reason,
    };
    let base = if path.is_dir() {
        path.to_owned()
    } else {
        path.parent().map(Path::to_owned).unwrap_or_default()
    };
    let abs = |p: &Path| {
        if p.is_absolute() {
            p.to_owned()
        } else {
            base.join(p)
        }
    };
    let (scenes, objects, manifest_template) = if path.is_dir() {
        let mut meshes: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| PlanError::Io {
                path: name.clone(),
                reason: e.to_string(),
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.is_file()
                    && p.extension().is_some_and(|x| {
                        x.eq_ignore_ascii_case("obj") || x.eq_ignore_ascii_case("stl")
                    })
            })
            .collect();
        meshes.sort();
        let objects = meshes
            .into_iter()
            .map(|mesh| ObjectItemSpec {
                id: mesh.file_name().map(|s| s.to_string_lossy().into_owned()),
                // Relative to the directory (joined with it below).
                mesh: mesh.file_name().map(PathBuf::from).unwrap_or(mesh),
                pose: None,
                mu: None,
                faces: None,
            })
            .collect();
        (Vec::new(), objects, None)
    } else {
        let text = read_text(path)?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let parse_err = |message: String| PlanError::SceneParse {
            file: name.clone(),
            message,
        };
        let split = |lines: Vec<LineSpec>| {
            let (mut s, mut o) = (Vec::new(), Vec::new());
            for l in lines {
                match l {
                    LineSpec::Scene(x) => s.push(x),
                    LineSpec::Object(x) => o.push(x),
                }
            }
            (s, o, None)
        };
        if ext == "jsonl" {
            let mut lines = Vec::new();
            for (i, line) in text.lines().enumerate() {
                if line.trim().is_empty() {
                    continue;
                }
                lines.push(serde_json::from_str::<LineSpec>(line).map_err(|e| {
                    parse_err(format!("line {}: not a scene or object item: {e}", i + 1))
                })?);
            }
            split(lines)
        } else if ext == "json" {
            if text.trim_start().starts_with('[') {
                split(
                    serde_json::from_str::<Vec<LineSpec>>(&text)
                        .map_err(|e| parse_err(e.to_string()))?,
                )
            } else {
                let t: ManifestTable =
                    serde_json::from_str(&text).map_err(|e| parse_err(e.to_string()))?;
                (t.scenes, t.objects, t.template)
            }
        } else {
            let t: ManifestTable =
                toml::from_str(&text).map_err(|e| parse_err(e.message().trim().to_owned()))?;
            (t.scenes, t.objects, t.template)
        }
    };
    let mut items = Vec::with_capacity(scenes.len() + objects.len());
    for s in scenes {
        let (id, p) = match s {
            SceneItemSpec::Path(p) => (p.display().to_string(), p),
            SceneItemSpec::Table { id, scene } => {
                (id.unwrap_or_else(|| scene.display().to_string()), scene)
            }
        };
        items.push(BatchItem::scene_file(id, abs(&p)));
    }
    if !objects.is_empty() {
        let tpl_path = match (template, manifest_template) {
            (Some(t), _) => t.to_owned(),
            (None, Some(t)) => abs(&t),
            (None, None) => {
                return Err(invalid(
                    "template",
                    "object items need a scene template (manifest `template` or --template)".into(),
                ));
            }
        };
        let tpl = Arc::new(SceneTemplate::load(&tpl_path)?);
        for mut o in objects {
            o.mesh = abs(&o.mesh);
            items.push(BatchItem::object(tpl.clone(), o));
        }
    }
    if items.is_empty() {
        return Err(invalid("items", "the manifest lists no items".into()));
    }
    let mut seen = HashSet::new();
    for it in &items {
        if !seen.insert(it.id.as_str()) {
            return Err(invalid("id", format!("item id `{}` appears twice", it.id)));
        }
    }
    Ok(items)
}

/// The result of one item: the report, or the error with its cause.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ItemResult {
    /// The plan report (`timings.load_ms` is the scene load time).
    Report(Box<PlanReport>),
    /// Why the item could not be planned.
    Error(String),
}

/// One output line: `{"item": id, "source": …, "report": {…}}` or `{…, "error": "…"}`.
#[derive(Debug, Clone, Serialize)]
pub struct BatchRecord {
    /// The item id.
    pub item: String,
    /// The scene or mesh planned.
    pub source: String,
    /// Report or error.
    #[serde(flatten)]
    pub result: ItemResult,
    /// The physics check of the planned grasp ([`plan_item_with`] with settings; `None`
    /// otherwise, or without a stable grasp); written as `"physics"` beside the report.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics: Option<crate::physics::PhysicsVerification>,
}

impl BatchRecord {
    /// The line (JSON, no trailing newline).
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).expect("a record always serialises")
    }
}

/// A finished item with its wall time (load + plan).
#[derive(Debug, Clone)]
pub struct ItemOutcome {
    /// The output record.
    pub record: BatchRecord,
    /// Wall time of the item.
    pub elapsed: Duration,
}

/// Loads and plans one item; every failure (including a panic, which would be a bug) is
/// an error record.
pub fn plan_item(item: &BatchItem) -> ItemOutcome {
    plan_item_with(item, None)
}

/// [`plan_item`], then (with `verify`) the physics check of the planned grasp
/// ([`crate::physics::verify_physics`] with these settings) into [`BatchRecord::physics`].
pub fn plan_item_with(
    item: &BatchItem,
    verify: Option<&crate::physics::PhysicsSettings>,
) -> ItemOutcome {
    plan_item_opts(
        item,
        &BatchOptions {
            verify: verify.cloned(),
            grasps: None,
        },
    )
}

/// What every item of a batch is planned with beyond its scene.
#[derive(Debug, Clone, Default)]
pub struct BatchOptions {
    /// Physics-check the planned grasp (and every grasp of a set) with these settings.
    pub verify: Option<crate::physics::PhysicsSettings>,
    /// Grasps per object: overrides every item's `settings.grasps` when given.
    pub grasps: Option<usize>,
}

impl BatchOptions {
    /// Valid physics settings, and at least one grasp per object when given.
    pub fn validate(&self) -> Result<(), PlanError> {
        if let Some(s) = &self.verify {
            s.validate()?;
        }
        if self.grasps == Some(0) {
            return Err(PlanError::InvalidSettings {
                field: "grasps per object".into(),
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}

/// [`plan_item_with`] with [`BatchOptions`]: with `grasps` the item's `settings.grasps` is
/// replaced; with `verify` each grasp of the set gets its own `physics`.
pub fn plan_item_opts(item: &BatchItem, options: &BatchOptions) -> ItemOutcome {
    let t = Instant::now();
    type Out = (PlanReport, Option<crate::physics::PhysicsVerification>);
    let run = || -> Result<Out, PlanError> {
        let mut scene = item.load()?;
        if let Some(k) = options.grasps {
            scene.file.settings.grasps = k;
        }
        let load_ms = t.elapsed().as_secs_f64() * 1e3;
        let mut report = crate::plan::plan(&scene)?.report;
        report.timings.load_ms = load_ms;
        let physics = match (&options.verify, &report.stability) {
            (Some(settings), Some(grasp)) => Some(crate::physics::verify_report_stability(
                &scene, grasp, settings,
            )?),
            _ => None,
        };
        if let Some(settings) = &options.verify {
            for g in &mut report.grasps {
                g.physics = Some(crate::physics::verify_report_stability(
                    &scene,
                    &g.stability,
                    settings,
                )?);
            }
        }
        Ok((report, physics))
    };
    let mut physics = None;
    let result = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(Ok((r, v))) => {
            physics = v;
            ItemResult::Report(Box::new(r))
        }
        Ok(Err(e)) => ItemResult::Error(error_chain(&e)),
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic".into());
            ItemResult::Error(format!("internal error: {msg}"))
        }
    };
    ItemOutcome {
        record: BatchRecord {
            item: item.id.clone(),
            source: item.source.clone(),
            result,
            physics,
        },
        elapsed: t.elapsed(),
    }
}

fn pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, PlanError> {
    if jobs == Some(0) {
        return Err(PlanError::InvalidSettings {
            field: "jobs".into(),
            reason: "must be at least 1".into(),
        });
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| PlanError::InvalidSettings {
            field: "jobs".into(),
            reason: e.to_string(),
        })
}

/// Plans every item on a pool of `jobs` threads (default: one per core), in input order.
pub fn plan_all(items: &[BatchItem], jobs: Option<usize>) -> Result<Vec<ItemOutcome>, PlanError> {
    Ok(pool(jobs)?.install(|| items.par_iter().map(plan_item).collect()))
}

/// [`plan_all`] with the physics check of each planned grasp ([`plan_item_with`]).
pub fn plan_all_with(
    items: &[BatchItem],
    jobs: Option<usize>,
    verify: Option<&crate::physics::PhysicsSettings>,
) -> Result<Vec<ItemOutcome>, PlanError> {
    let options = BatchOptions {
        verify: verify.cloned(),
        grasps: None,
    };
    plan_all_opts(items, jobs, &options)
}

/// [`plan_all`] with [`BatchOptions`] ([`plan_item_opts`]).
pub fn plan_all_opts(
    items: &[BatchItem],
    jobs: Option<usize>,
    options: &BatchOptions,
) -> Result<Vec<ItemOutcome>, PlanError> {
    options.validate()?;
    Ok(pool(jobs)?.install(|| {
        items
            .par_iter()
            .map(|it| plan_item_opts(it, options))
            .collect()
    }))
}

/// Plans every item on a pool of `jobs` threads, handing each outcome to `sink` on the
/// calling thread in input order, as soon as it and every item before it are done (so the
/// output is the same whatever the thread count and timing; outcomes that finish early
/// wait in a reorder buffer).
pub fn run_batch(
    items: &[BatchItem],
    jobs: Option<usize>,
    sink: impl FnMut(ItemOutcome),
) -> Result<(), PlanError> {
    run_batch_with(items, jobs, None, sink)
}

/// [`run_batch`] with the physics check of each planned grasp ([`plan_item_with`]).
pub fn run_batch_with(
    items: &[BatchItem],
    jobs: Option<usize>,
    verify: Option<&crate::physics::PhysicsSettings>,
    sink: impl FnMut(ItemOutcome),
) -> Result<(), PlanError> {
    let options = BatchOptions {
        verify: verify.cloned(),
        grasps: None,
    };
    run_batch_opts(items, jobs, &options, sink)
}

/// [`run_batch`] with [`BatchOptions`] ([`plan_item_opts`]).
pub fn run_batch_opts(
    items: &[BatchItem],
    jobs: Option<usize>,
    options: &BatchOptions,
    mut sink: impl FnMut(ItemOutcome),
) -> Result<(), PlanError> {
    options.validate()?;
    let pool = pool(jobs)?;
    let (tx, rx) = std::sync::mpsc::channel::<(usize, ItemOutcome)>();
    std::thread::scope(|s| {
        s.spawn(move || {
            pool.install(|| {
                items
                    .par_iter()
                    .enumerate()
                    .for_each_with(tx, |tx, (index, it)| {
                        // The receiver outlives the senders; a send cannot fail.
                        let _ = tx.send((index, plan_item_opts(it, options)));
                    });
            });
        });
        let mut waiting = std::collections::BTreeMap::new();
        let mut next = 0;
        for (index, outcome) in rx {
            waiting.insert(index, outcome);
            while let Some(outcome) = waiting.remove(&next) {
                sink(outcome);
                next += 1;
            }
        }
    });
    Ok(())
}

/// The JSON Lines output: every line written whole and flushed.
#[derive(Debug)]
pub struct ResultsWriter {
    file: File,
    path: PathBuf,
}

impl ResultsWriter {
    /// Opens `path`. Without `resume` the file is truncated. With `resume` the ids of its
    /// complete lines are returned (to skip) and a last line without its newline — from a
    /// killed run — is cut off, so that item is planned again. A complete line that is not
    /// a record is an error (the file is not ours).
    pub fn open(path: &Path, resume: bool) -> Result<(Self, HashSet<String>), PlanError> {
        let name = path.display().to_string();
        let werr = |e: std::io::Error| PlanError::Write {
            path: name.clone(),
            reason: e.to_string(),
        };
        let mut done = HashSet::new();
        if resume && path.exists() {
            let bytes = std::fs::read(path).map_err(|e| PlanError::Io {
                path: name.clone(),
                reason: e.to_string(),
            })?;
            let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            for (n, line) in bytes[..keep].split(|&b| b == b'\n').enumerate() {
                if line.iter().all(u8::is_ascii_whitespace) {
                    continue;
                }
                let id = serde_json::from_slice::<serde_json::Value>(line)
                    .ok()
                    .and_then(|v| v.get("item").and_then(|i| i.as_str()).map(str::to_owned))
                    .ok_or_else(|| PlanError::SceneParse {
                        file: name.clone(),
                        message: format!("line {}: not a batch record", n + 1),
                    })?;
                done.insert(id);
            }
            let f = OpenOptions::new().write(true).open(path).map_err(werr)?;
            f.set_len(keep as u64).map_err(werr)?;
        }
        let file = if resume {
            OpenOptions::new().create(true).append(true).open(path)
        } else {
            File::create(path)
        }
        .map_err(werr)?;
        Ok((
            Self {
                file,
                path: path.to_owned(),
            },
            done,
        ))
    }

    /// Appends one record as a single write of the whole line, then flushes.
    pub fn write(&mut self, record: &BatchRecord) -> Result<(), PlanError> {
        let mut line = record.to_json_line();
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|e| PlanError::Write {
                path: self.path.display().to_string(),
                reason: e.to_string(),
            })
    }
}

/// The grasps per object the summaries count objects against (issue target of a set of
/// K = 10: at least 5 distinct grasps).
pub const SET_TARGET: usize = 5;

/// The grasps a report contributes to a dataset: its set's grasps (`settings.grasps` > 1),
/// else 1 for a feasible grasp, else 0 (the records of `crate::dataset`).
pub fn grasp_count(report: &PlanReport) -> usize {
    if !report.grasps.is_empty() {
        report.grasps.len()
    } else {
        usize::from(report.status == PlanStatus::Feasible && report.stability.is_some())
    }
}

/// Counts and time statistics of a batch run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BatchSummary {
    /// Items planned in this run.
    pub items: usize,
    /// Items skipped as already done (`--resume`).
    pub skipped: usize,
    /// Feasible grasps.
    pub feasible: usize,
    /// Stable grasps exist, none feasible.
    pub infeasible: usize,
    /// No stable grasp.
    pub no_stable_grasp: usize,
    /// Items that failed (bad input).
    pub errors: usize,
    /// Grasps found: the grasps of every item's set, or its one feasible grasp
    /// ([`grasp_count`]).
    pub grasps: usize,
    /// Items (distinct objects) with at least one grasp.
    pub with_grasp: usize,
    /// Items with at least [`SET_TARGET`] grasps.
    pub with_set_target: usize,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Per-item wall times (ms), sorted.
    pub item_ms: Vec<f64>,
}

impl BatchSummary {
    /// Adds one outcome.
    pub fn add(&mut self, o: &ItemOutcome) {
        self.items += 1;
        match &o.record.result {
            ItemResult::Report(r) => {
                match r.status {
                    PlanStatus::Feasible => self.feasible += 1,
                    PlanStatus::Infeasible => self.infeasible += 1,
                    PlanStatus::NoStableGrasp => self.no_stable_grasp += 1,
                }
                let n = grasp_count(r);
                self.grasps += n;
                self.with_grasp += usize::from(n >= 1);
                self.with_set_target += usize::from(n >= SET_TARGET);
            }
            ItemResult::Error(_) => self.errors += 1,
        }
        let ms = o.elapsed.as_secs_f64() * 1e3;
        let at = self.item_ms.partition_point(|&x| x < ms);
        self.item_ms.insert(at, ms);
    }

    /// Grasps ([`Self::grasps`]) per wall-clock second (feasible items per second when
    /// one grasp per item is asked for).
    pub fn grasps_per_second(&self) -> f64 {
        if self.wall_s > 0.0 {
            self.grasps as f64 / self.wall_s
        } else {
            0.0
        }
    }

    /// The `p`-quantile (0…1) of the per-item time (ms), nearest rank; 0 when empty.
    pub fn quantile_ms(&self, p: f64) -> f64 {
        if self.item_ms.is_empty() {
            return 0.0;
        }
        let rank = (p * self.item_ms.len() as f64).ceil() as usize;
        self.item_ms[rank.clamp(1, self.item_ms.len()) - 1]
    }
}

impl std::fmt::Display for BatchSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "items {} (skipped {} already done): feasible {}, stable but infeasible {}, \
             no stable grasp {}, errors {}",
            self.items,
            self.skipped,
            self.feasible,
            self.infeasible,
            self.no_stable_grasp,
            self.errors
        )?;
        writeln!(
            f,
            "grasps {}: {} items with ≥ 1, {} with ≥ {SET_TARGET}",
            self.grasps, self.with_grasp, self.with_set_target
        )?;
        write!(
            f,
            "wall {:.2} s, {:.1} grasps/s, per item median {:.1} ms, p95 {:.1} ms",
            self.wall_s,
            self.grasps_per_second(),
            self.quantile_ms(0.5),
            self.quantile_ms(0.95)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use grasp_testkit::{ScratchDir, asset};

    fn template_text() -> String {
        let urdf = asset("robots/puma560_salisbury.urdf");
        format!(
            "[robot]\nurdf = \"{}\"\n\
             [object]\nbox = [0.05, 0.06, 0.06]\npose = {{ position = [0.30, 0.62, 0.451] }}\n\
             mu = 0.5\nfaces = [2, 3, 4]\n\
             [[obstacles]]\nname = \"table\"\nbox = [1.0, 0.7, 0.45]\n\
             pose = {{ position = [0.30, 0.65, 0.225] }}\n\
             [settings.search]\nmax_candidates = 4\n\
             [settings.feasibility]\nmax_iterations = 100\n",
            urdf.display()
        )
    }

    fn tmpdir(tag: &str) -> ScratchDir {
        ScratchDir::new(&format!("batch-{tag}"))
    }

    #[test]
    fn manifest_forms_and_errors() {
        let d = tmpdir("manifest");
        std::fs::write(d.join("t.toml"), template_text()).unwrap();
        std::fs::write(
            d.join("m.toml"),
            "template = \"t.toml\"\nscenes = [\"t.toml\", { id = \"s2\", scene = \"t.toml\" }]\n\
             [[objects]]\nmesh = \"a.obj\"\nmu = 0.3\n",
        )
        .unwrap();
        let items = load_manifest(&d.join("m.toml"), None).unwrap();
        let ids: Vec<_> = items.iter().map(|i| i.id.as_str()).collect();
        assert_eq!(ids, ["t.toml", "s2", "a"]);
        std::fs::write(
            d.join("m.jsonl"),
            "{\"scene\": \"t.toml\", \"id\": \"x\"}\n\n{\"mesh\": \"b.stl\", \"faces\": [0, 1, 2]}\n",
        )
        .unwrap();
        let items = load_manifest(&d.join("m.jsonl"), Some(&d.join("t.toml"))).unwrap();
        assert_eq!(items.len(), 2);
        assert_eq!(items[1].id, "b");
        // Mesh items without a template, duplicate ids, unknown keys: errors naming the cause.
        std::fs::write(d.join("n.json"), "[{\"mesh\": \"a.obj\"}]").unwrap();
        let e = load_manifest(&d.join("n.json"), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("template"), "{e}");
        std::fs::write(d.join("dup.json"), "{\"scenes\": [\"t.toml\", \"t.toml\"]}").unwrap();
        let e = load_manifest(&d.join("dup.json"), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("appears twice"), "{e}");
        std::fs::write(d.join("bad.toml"), "scenez = []\n").unwrap();
        let e = load_manifest(&d.join("bad.toml"), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("scenez"), "{e}");
    }

    #[test]
    fn bad_items_are_error_records_and_order_is_kept() {
        let d = tmpdir("items");
        std::fs::write(d.join("t.toml"), template_text()).unwrap();
        let objs = crate::objects::generate_objects(3, 1).unwrap();
        crate::objects::write_object_set(&d, &objs).unwrap();
        std::fs::write(d.join("broken.obj"), "v 0 0 0\nf 1 1 1\n").unwrap();
        let tpl = Arc::new(SceneTemplate::load(&d.join("t.toml")).unwrap());
        let mut items: Vec<BatchItem> =
            ["obj_0000.obj", "broken.obj", "missing.obj", "obj_0001.obj"]
                .iter()
                .map(|m| {
                    BatchItem::object(
                        tpl.clone(),
                        ObjectItemSpec {
                            id: None,
                            mesh: d.join(m),
                            pose: None,
                            mu: None,
                            faces: None,
                        },
                    )
                })
                .collect();
        items.push(BatchItem::scene_file("nope", d.join("nope.toml")));
        let out = plan_all(&items, Some(2)).unwrap();
        let ids: Vec<_> = out.iter().map(|o| o.record.item.as_str()).collect();
        assert_eq!(ids, ["obj_0000", "broken", "missing", "obj_0001", "nope"]);
        for (i, o) in out.iter().enumerate() {
            let is_err = matches!(o.record.result, ItemResult::Error(_));
            assert_eq!(
                is_err,
                (1..=2).contains(&i) || i == 4,
                "{i}: {:?}",
                o.record
            );
        }
        if let ItemResult::Error(e) = &out[2].record.result {
            assert!(e.contains("missing.obj"), "{e}");
        }
        // Same content as planning each item alone (timings aside).
        for (it, o) in items.iter().zip(&out) {
            let alone = plan_item(it);
            assert_eq!(strip(&alone.record), strip(&o.record));
        }
        assert!(plan_all(&items, Some(0)).is_err());
    }

    fn strip(r: &BatchRecord) -> serde_json::Value {
        let mut v = serde_json::to_value(r).unwrap();
        if let Some(rep) = v.get_mut("report") {
            rep.as_object_mut().unwrap().remove("timings");
        }
        v
    }

    #[test]
    fn resume_drops_truncated_line_and_rejects_foreign_lines() {
        let d = tmpdir("resume");
        let p = d.join("out.jsonl");
        std::fs::write(
            &p,
            "{\"item\":\"a\",\"error\":\"x\"}\n{\"item\":\"b\",\"err",
        )
        .unwrap();
        let (mut w, done) = ResultsWriter::open(&p, true).unwrap();
        assert_eq!(done, HashSet::from(["a".to_owned()]));
        w.write(&BatchRecord {
            item: "b".into(),
            source: "s".into(),
            result: ItemResult::Error("e".into()),
            physics: None,
        })
        .unwrap();
        drop(w);
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(
            text,
            "{\"item\":\"a\",\"error\":\"x\"}\n{\"item\":\"b\",\"source\":\"s\",\"error\":\"e\"}\n"
        );
        std::fs::write(&p, "not json\n").unwrap();
        assert!(ResultsWriter::open(&p, true).is_err());
        let (_, done) = ResultsWriter::open(&p, false).unwrap();
        assert!(done.is_empty());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "");
    }

    #[test]
    fn summary_quantiles() {
        let mut s = BatchSummary::default();
        for (i, ms) in [5u64, 1, 3, 2, 4].iter().enumerate() {
            s.add(&ItemOutcome {
                record: BatchRecord {
                    item: i.to_string(),
                    source: String::new(),
                    result: ItemResult::Error("e".into()),
                    physics: None,
                },
                elapsed: Duration::from_millis(*ms),
            });
        }
        assert_eq!(s.errors, 5);
        assert!((s.quantile_ms(0.5) - 3.0).abs() < 1e-9);
        assert!((s.quantile_ms(0.95) - 5.0).abs() < 1e-9);
        assert!((s.quantile_ms(0.2) - 1.0).abs() < 1e-9);
    }
}
