//! Grasp datasets: the grasp sets of many objects (`settings.grasps` = K, planned like
//! [`crate::batch`]) as flat records, for dataset users (DexGraspNet / BODex style).
//!
//! A dataset directory holds
//! * `grasps.jsonl` — one [`GraspRecord`] per grasp: object id, mesh SHA-256, grasp rank,
//!   faces, contacts, fingers, q, wrist pose, scores, physics verdict when verified;
//! * `objects.jsonl` — one [`ObjectSummary`] per object (status, grasps found, errors),
//!   written after the object's grasps: an object is done when its summary is there;
//! * `grasps.parquet` — the records of `grasps.jsonl` as one Parquet table (same column
//!   names; nested arrays flattened into lists), rewritten whole at the end of each run.
//!
//! A run with `resume` keeps the objects already summarised and plans only the others: a
//! cut last line (a killed run) is dropped, and so are the grasps of an object without its
//! summary.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::{Field, RowAccessor};
use parquet::schema::parser::parse_message_type;
use serde::{Deserialize, Serialize};

use crate::batch::{BatchItem, BatchOptions, BatchRecord, ItemResult, SET_TARGET};
use crate::error::PlanError;
use crate::report::PlanReport;

/// The grasp records file of a dataset directory.
pub const GRASPS_JSONL: &str = "grasps.jsonl";
/// The per-object summary file of a dataset directory.
pub const OBJECTS_JSONL: &str = "objects.jsonl";
/// The Parquet table of the grasp records.
pub const GRASPS_PARQUET: &str = "grasps.parquet";

/// One grasp of one object: a line of `grasps.jsonl`, a row of `grasps.parquet`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspRecord {
    /// The object's item id.
    pub object: String,
    /// The scene or mesh planned.
    pub source: String,
    /// SHA-256 of the object's mesh file (`None` for a box object).
    pub mesh_sha256: Option<String>,
    /// Rank in the object's grasp set (0 = best score).
    pub grasp: u32,
    /// Face triple, contact order.
    pub faces: [u32; 3],
    /// Contact points (m, world frame), contact order.
    pub contact_points: [[f64; 3]; 3],
    /// Outward face normals at the contacts, contact order.
    pub contact_normals: [[f64; 3]; 3],
    /// Finger on each contact.
    pub fingers: [String; 3],
    /// Joint angles (rad), model order.
    pub q: Vec<f64>,
    /// Wrist position (m).
    pub wrist_position: [f64; 3],
    /// Wrist orientation, quaternion `[x, y, z, w]`.
    pub wrist_quaternion: [f64; 4],
    /// Stability margin (m).
    pub margin: f64,
    /// Ferrari–Canny ε (L1).
    pub epsilon: f64,
    /// Joint-limit term (0…1); `None` for a one-grasp plan (not scored).
    pub joint_limits: Option<f64>,
    /// Clearance (m, capped); `None` for a one-grasp plan.
    pub clearance: Option<f64>,
    /// Score (0…1); `None` for a one-grasp plan.
    pub score: Option<f64>,
    /// The rigid-body check passed (`None` when not verified).
    pub physics_passed: Option<bool>,
}

/// One object of a dataset: a line of `objects.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSummary {
    /// The object's item id.
    pub object: String,
    /// The scene or mesh planned.
    pub source: String,
    /// SHA-256 of the object's mesh file.
    pub mesh_sha256: Option<String>,
    /// Plan status (`feasible`, …), `None` when the item failed.
    pub status: Option<String>,
    /// Why not feasible, or the error.
    pub reason: Option<String>,
    /// Grasps in the set (records written).
    pub grasps: usize,
    /// Grasps whose rigid-body check passed (`None` when not verified).
    pub physics_passed: Option<usize>,
    /// Candidates the search ran or rejected.
    pub candidates: usize,
    /// Wall time of the object (ms).
    pub elapsed_ms: f64,
}

/// The records of one planned item: one [`GraspRecord`] per grasp of its set (a report of
/// one grasp contributes its feasible grasp) and its [`ObjectSummary`].
pub fn object_records(record: &BatchRecord, elapsed_ms: f64) -> (Vec<GraspRecord>, ObjectSummary) {
    let mut summary = ObjectSummary {
        object: record.item.clone(),
        source: record.source.clone(),
        mesh_sha256: None,
        status: None,
        reason: None,
        grasps: 0,
        physics_passed: None,
        candidates: 0,
        elapsed_ms,
    };
    let report = match &record.result {
        ItemResult::Report(r) => r,
        ItemResult::Error(e) => {
            summary.reason = Some(e.clone());
            return (Vec::new(), summary);
        }
    };
    summary.mesh_sha256 = report.scene.object.sha256.clone();
    summary.status = Some(report.status.to_string());
    summary.reason = report.reason.clone();
    summary.candidates = report.candidates.len();
    let grasps = grasp_records(record, report);
    summary.grasps = grasps.len();
    let verdicts: Vec<bool> = grasps.iter().filter_map(|g| g.physics_passed).collect();
    if !verdicts.is_empty() {
        summary.physics_passed = Some(verdicts.iter().filter(|&&p| p).count());
    }
    (grasps, summary)
}

fn grasp_records(record: &BatchRecord, report: &PlanReport) -> Vec<GraspRecord> {
    let base = |rank: usize, stability: &grasp_core::StableGrasp| GraspRecord {
        object: record.item.clone(),
        source: record.source.clone(),
        mesh_sha256: report.scene.object.sha256.clone(),
        grasp: rank as u32,
        faces: stability.faces.map(|f| f as u32),
        contact_points: std::array::from_fn(|c| stability.contacts[c].point.into()),
        contact_normals: std::array::from_fn(|c| stability.contacts[c].normal.into()),
        fingers: report.fingers.clone(),
        q: report.q.clone(),
        wrist_position: report.wrist_pose.position,
        wrist_quaternion: report.wrist_pose.quaternion,
        margin: stability.margin,
        epsilon: stability.quality.as_ref().map_or(0.0, |q| q.epsilon_l1),
        joint_limits: None,
        clearance: None,
        score: None,
        physics_passed: None,
    };
    if report.grasps.is_empty() {
        // One grasp asked for: the feasible grasp, unscored.
        return match (&report.status, &report.stability) {
            (crate::PlanStatus::Feasible, Some(g)) => {
                let mut r = base(0, g);
                r.physics_passed = record.physics.as_ref().map(|p| p.passed);
                vec![r]
            }
            _ => Vec::new(),
        };
    }
    report
        .grasps
        .iter()
        .enumerate()
        .map(|(rank, g)| GraspRecord {
            fingers: g.fingers.clone(),
            q: g.q.clone(),
            wrist_position: g.wrist_pose.position,
            wrist_quaternion: g.wrist_pose.quaternion,
            joint_limits: Some(g.scores.joint_limits),
            clearance: Some(g.scores.clearance),
            score: Some(g.scores.score),
            physics_passed: g.physics.as_ref().map(|p| p.passed),
            ..base(rank, &g.stability)
        })
        .collect()
}

/// The two JSON Lines files of a dataset directory, every line written whole and flushed.
#[derive(Debug)]
pub struct DatasetWriter {
    dir: PathBuf,
    grasps: File,
    objects: File,
    /// Every record of the dataset, for the Parquet table: this run's as planned, earlier
    /// runs' from the previous table where it has them (exact), else from the JSON Lines.
    rows: Vec<GraspRecord>,
}

fn io_err(path: &Path, e: std::io::Error) -> PlanError {
    PlanError::Write {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// The complete lines of a JSON Lines file (a cut last line dropped), each parsed as `T`;
/// an unparsable complete line is an error naming the file and line.
fn read_lines<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>, PlanError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let bytes = std::fs::read(path).map_err(|e| PlanError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    bytes[..keep]
        .split(|&b| b == b'\n')
        .enumerate()
        .filter(|(_, l)| !l.iter().all(u8::is_ascii_whitespace))
        .map(|(n, l)| {
            serde_json::from_slice(l).map_err(|e| PlanError::SceneParse {
                file: path.display().to_string(),
                message: format!("line {}: not a dataset record: {e}", n + 1),
            })
        })
        .collect()
}

/// Writes `lines` (each a JSON value) as a JSON Lines file, atomically.
fn rewrite_lines<T: Serialize>(path: &Path, lines: &[T]) -> Result<(), PlanError> {
    let mut text = String::new();
    for l in lines {
        text.push_str(&serde_json::to_string(l).expect("records serialise"));
        text.push('\n');
    }
    crate::io::write_atomic(path, text.as_bytes())
}

impl DatasetWriter {
    /// Opens the dataset in `dir` (created). Without `resume` both files start empty. With
    /// `resume` the ids of the summarised objects are returned (to skip), a cut last line
    /// is dropped, and grasp records of objects without a summary are removed.
    pub fn open(dir: &Path, resume: bool) -> Result<(Self, HashSet<String>), PlanError> {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        let (gp, op) = (dir.join(GRASPS_JSONL), dir.join(OBJECTS_JSONL));
        let mut done = HashSet::new();
        let mut rows = Vec::new();
        if resume {
            let objects: Vec<ObjectSummary> = read_lines(&op)?;
            done = objects.iter().map(|o| o.object.clone()).collect();
            let grasps: Vec<GraspRecord> = read_lines(&gp)?;
            let kept: Vec<GraspRecord> = grasps
                .into_iter()
                .filter(|g| done.contains(&g.object))
                .collect();
            rewrite_lines(&op, &objects)?;
            rewrite_lines(&gp, &kept)?;
            rows = previous_rows(&dir.join(GRASPS_PARQUET), kept);
        } else {
            rewrite_lines::<GraspRecord>(&op, &[])?;
            rewrite_lines::<GraspRecord>(&gp, &[])?;
        }
        let append = |p: &Path| {
            OpenOptions::new()
                .append(true)
                .open(p)
                .map_err(|e| io_err(p, e))
        };
        Ok((
            Self {
                dir: dir.to_owned(),
                grasps: append(&gp)?,
                objects: append(&op)?,
                rows,
            },
            done,
        ))
    }

    /// Appends one object: its grasp records, then (flushed after them) its summary.
    pub fn write_object(
        &mut self,
        grasps: &[GraspRecord],
        summary: &ObjectSummary,
    ) -> Result<(), PlanError> {
        let mut text = String::new();
        for g in grasps {
            text.push_str(&serde_json::to_string(g).expect("records serialise"));
            text.push('\n');
        }
        let gp = self.dir.join(GRASPS_JSONL);
        self.grasps
            .write_all(text.as_bytes())
            .and_then(|()| self.grasps.flush())
            .map_err(|e| io_err(&gp, e))?;
        let mut line = serde_json::to_string(summary).expect("records serialise");
        line.push('\n');
        let op = self.dir.join(OBJECTS_JSONL);
        self.objects
            .write_all(line.as_bytes())
            .and_then(|()| self.objects.flush())
            .map_err(|e| io_err(&op, e))?;
        self.rows.extend_from_slice(grasps);
        Ok(())
    }

    /// Writes `grasps.parquet` with every record of the dataset (the records of
    /// `grasps.jsonl`, in its order), atomically; returns the number of rows.
    pub fn finish(self) -> Result<usize, PlanError> {
        write_parquet(&self.dir.join(GRASPS_PARQUET), &self.rows)?;
        Ok(self.rows.len())
    }
}

/// The records kept from earlier runs (`kept`, read from the JSON Lines, whose float
/// parsing is best-effort) with each object's rows taken from the previous Parquet table
/// instead when it holds the same rows for that object (exact doubles).
fn previous_rows(table: &Path, kept: Vec<GraspRecord>) -> Vec<GraspRecord> {
    let Ok(previous) = read_parquet(table) else {
        return kept;
    };
    let mut out = Vec::with_capacity(kept.len());
    let mut i = 0;
    while i < kept.len() {
        let id = &kept[i].object;
        let n = kept[i..].iter().take_while(|r| &r.object == id).count();
        let exact: Vec<&GraspRecord> = previous.iter().filter(|r| &r.object == id).collect();
        let same = exact.len() == n
            && exact
                .iter()
                .zip(&kept[i..i + n])
                .all(|(a, b)| a.grasp == b.grasp);
        if same {
            out.extend(exact.into_iter().cloned());
        } else {
            out.extend_from_slice(&kept[i..i + n]);
        }
        i += n;
    }
    out
}

/// Counts of a dataset run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DatasetSummary {
    /// Objects planned in this run.
    pub objects: usize,
    /// Objects skipped as already done (`resume`).
    pub skipped: usize,
    /// Grasps written in this run.
    pub grasps: usize,
    /// Grasps of this run whose rigid-body check passed.
    pub physics_passed: usize,
    /// Objects that failed (bad input).
    pub errors: usize,
    /// Grasps of each object planned in this run, in manifest order.
    pub per_object: Vec<usize>,
    /// Rows of `grasps.parquet` (every run's grasps).
    pub rows: usize,
    /// Wall time of the run (s).
    pub wall_s: f64,
}

impl std::fmt::Display for DatasetSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at_least = |k: usize| self.per_object.iter().filter(|&&n| n >= k).count();
        write!(
            f,
            "objects {} (skipped {} already done, {} errors): {} grasps ({} physics passed), \
             {} objects with ≥ 1, {} with ≥ {SET_TARGET}; {} rows in {GRASPS_PARQUET}; wall {:.2} s, \
             {:.2} grasps/s",
            self.objects,
            self.skipped,
            self.errors,
            self.grasps,
            self.physics_passed,
            at_least(1),
            at_least(SET_TARGET),
            self.rows,
            self.wall_s,
            if self.wall_s > 0.0 {
                self.grasps as f64 / self.wall_s
            } else {
                0.0
            }
        )
    }
}

/// Plans the items not yet in the dataset at `dir` (all of them without `resume`; at most
/// `limit` of them) on `jobs` threads with `options`, writing each object's records in
/// manifest order ([`DatasetWriter`]), then `grasps.parquet`. `progress` sees each
/// object's summary as it is written.
pub fn build_dataset(
    items: &[BatchItem],
    dir: &Path,
    options: &BatchOptions,
    jobs: Option<usize>,
    resume: bool,
    limit: Option<usize>,
    mut progress: impl FnMut(&ObjectSummary),
) -> Result<DatasetSummary, PlanError> {
    let start = std::time::Instant::now();
    let (mut writer, done) = DatasetWriter::open(dir, resume)?;
    let mut pending: Vec<BatchItem> = items
        .iter()
        .filter(|it| !done.contains(&it.id))
        .cloned()
        .collect();
    let mut summary = DatasetSummary {
        skipped: items.len() - pending.len(),
        ..DatasetSummary::default()
    };
    if let Some(n) = limit {
        pending.truncate(n);
    }
    let mut write_err = None;
    crate::batch::run_batch_opts(&pending, jobs, options, |outcome| {
        if write_err.is_some() {
            return;
        }
        let (grasps, object) = object_records(&outcome.record, outcome.elapsed.as_secs_f64() * 1e3);
        if let Err(e) = writer.write_object(&grasps, &object) {
            write_err = Some(e);
            return;
        }
        summary.objects += 1;
        summary.grasps += grasps.len();
        summary.physics_passed += object.physics_passed.unwrap_or(0);
        summary.errors += usize::from(object.status.is_none());
        summary.per_object.push(grasps.len());
        progress(&object);
    })?;
    if let Some(e) = write_err {
        return Err(e);
    }
    summary.rows = writer.finish()?;
    summary.wall_s = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// Every grasp record of a `grasps.jsonl` (a cut last line dropped).
pub fn read_grasps_jsonl(path: &Path) -> Result<Vec<GraspRecord>, PlanError> {
    read_lines(path)
}

/// Every object summary of an `objects.jsonl` (a cut last line dropped).
pub fn read_objects_jsonl(path: &Path) -> Result<Vec<ObjectSummary>, PlanError> {
    read_lines(path)
}

/// The Parquet schema of [`GraspRecord`]: scalars as columns, arrays as lists
/// (`contact_points` and `contact_normals` flattened to 9 values, contact-major).
const PARQUET_SCHEMA: &str = "
message grasp_record {
  REQUIRED BYTE_ARRAY object (UTF8);
  REQUIRED BYTE_ARRAY source (UTF8);
  OPTIONAL BYTE_ARRAY mesh_sha256 (UTF8);
  REQUIRED INT64 grasp;
  REQUIRED group faces (LIST) { repeated group list { required INT64 element; } }
  REQUIRED group contact_points (LIST) { repeated group list { required DOUBLE element; } }
  REQUIRED group contact_normals (LIST) { repeated group list { required DOUBLE element; } }
  REQUIRED group fingers (LIST) { repeated group list { required BYTE_ARRAY element (UTF8); } }
  REQUIRED group q (LIST) { repeated group list { required DOUBLE element; } }
  REQUIRED group wrist_position (LIST) { repeated group list { required DOUBLE element; } }
  REQUIRED group wrist_quaternion (LIST) { repeated group list { required DOUBLE element; } }
  REQUIRED DOUBLE margin;
  REQUIRED DOUBLE epsilon;
  OPTIONAL DOUBLE joint_limits;
  OPTIONAL DOUBLE clearance;
  OPTIONAL DOUBLE score;
  OPTIONAL BOOLEAN physics_passed;
}";

/// A column's values with its definition and repetition levels.
struct Column<T> {
    values: Vec<T>,
    def: Vec<i16>,
    rep: Vec<i16>,
}

impl<T> Column<T> {
    /// A required column: one value per row.
    fn required(values: Vec<T>) -> Self {
        Self {
            values,
            def: Vec::new(),
            rep: Vec::new(),
        }
    }
    /// An optional column: `None` rows are nulls.
    fn optional(rows: impl Iterator<Item = Option<T>>) -> Self {
        let mut c = Self::required(Vec::new());
        for r in rows {
            c.def.push(i16::from(r.is_some()));
            c.values.extend(r);
        }
        c
    }
    /// A required list column: each row's elements (an empty list is def 0).
    fn list(rows: impl Iterator<Item = Vec<T>>) -> Self {
        let mut c = Self::required(Vec::new());
        for r in rows {
            if r.is_empty() {
                c.def.push(0);
                c.rep.push(0);
            }
            for (k, v) in r.into_iter().enumerate() {
                c.def.push(1);
                c.rep.push(i16::from(k > 0));
                c.values.push(v);
            }
        }
        c
    }
    fn levels(&self) -> (Option<&[i16]>, Option<&[i16]>) {
        fn present(v: &[i16]) -> Option<&[i16]> {
            (!v.is_empty()).then_some(v)
        }
        (present(&self.def), present(&self.rep))
    }
}

/// The columns of the records, in schema order.
enum AnyColumn {
    Text(Column<ByteArray>),
    Int(Column<i64>),
    Float(Column<f64>),
    Bool(Column<bool>),
}

fn columns(records: &[GraspRecord]) -> Vec<AnyColumn> {
    use AnyColumn::*;
    let text = |s: &str| ByteArray::from(s);
    let f =
        |get: fn(&GraspRecord) -> f64| Float(Column::required(records.iter().map(get).collect()));
    let fl = |get: fn(&GraspRecord) -> Vec<f64>| Float(Column::list(records.iter().map(get)));
    vec![
        Text(Column::required(
            records.iter().map(|r| text(&r.object)).collect(),
        )),
        Text(Column::required(
            records.iter().map(|r| text(&r.source)).collect(),
        )),
        Text(Column::optional(
            records.iter().map(|r| r.mesh_sha256.as_deref().map(text)),
        )),
        Int(Column::required(
            records.iter().map(|r| i64::from(r.grasp)).collect(),
        )),
        Int(Column::list(
            records
                .iter()
                .map(|r| r.faces.iter().map(|&f| i64::from(f)).collect()),
        )),
        fl(|r| r.contact_points.iter().flatten().copied().collect()),
        fl(|r| r.contact_normals.iter().flatten().copied().collect()),
        Text(Column::list(
            records
                .iter()
                .map(|r| r.fingers.iter().map(|s| text(s)).collect()),
        )),
        fl(|r| r.q.clone()),
        fl(|r| r.wrist_position.to_vec()),
        fl(|r| r.wrist_quaternion.to_vec()),
        f(|r| r.margin),
        f(|r| r.epsilon),
        Float(Column::optional(records.iter().map(|r| r.joint_limits))),
        Float(Column::optional(records.iter().map(|r| r.clearance))),
        Float(Column::optional(records.iter().map(|r| r.score))),
        Bool(Column::optional(records.iter().map(|r| r.physics_passed))),
    ]
}

fn parquet_err(path: &Path, e: parquet::errors::ParquetError) -> PlanError {
    PlanError::Write {
        path: path.display().to_string(),
        reason: format!("parquet: {e}"),
    }
}

/// Writes the records as a Parquet file (one row group, uncompressed), atomically.
pub fn write_parquet(path: &Path, records: &[GraspRecord]) -> Result<(), PlanError> {
    let err = |e| parquet_err(path, e);
    let schema = Arc::new(parse_message_type(PARQUET_SCHEMA).map_err(err)?);
    let props = Arc::new(WriterProperties::builder().build());
    let mut writer = SerializedFileWriter::new(Vec::new(), schema, props).map_err(err)?;
    let mut group = writer.next_row_group().map_err(err)?;
    for column in columns(records) {
        let mut out = group
            .next_column()
            .map_err(err)?
            .expect("the schema has a column per record field");
        match &column {
            AnyColumn::Text(c) => {
                let (d, r) = c.levels();
                out.typed::<ByteArrayType>().write_batch(&c.values, d, r)
            }
            AnyColumn::Int(c) => {
                let (d, r) = c.levels();
                out.typed::<Int64Type>().write_batch(&c.values, d, r)
            }
            AnyColumn::Float(c) => {
                let (d, r) = c.levels();
                out.typed::<DoubleType>().write_batch(&c.values, d, r)
            }
            AnyColumn::Bool(c) => {
                let (d, r) = c.levels();
                out.typed::<BoolType>().write_batch(&c.values, d, r)
            }
        }
        .map_err(err)?;
        out.close().map_err(err)?;
    }
    group.close().map_err(err)?;
    let bytes = writer.into_inner().map_err(err)?;
    crate::io::write_atomic(path, &bytes)
}

/// Reads a Parquet file written by [`write_parquet`] back into records.
pub fn read_parquet(path: &Path) -> Result<Vec<GraspRecord>, PlanError> {
    let bad = |reason: String| PlanError::SceneParse {
        file: path.display().to_string(),
        message: reason,
    };
    let file = File::open(path).map_err(|e| PlanError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let reader = SerializedFileReader::new(file).map_err(|e| bad(e.to_string()))?;
    let rows = reader.get_row_iter(None).map_err(|e| bad(e.to_string()))?;
    rows.map(|row| {
        let row = row.map_err(|e| bad(e.to_string()))?;
        record_of_row(&row).map_err(|e| bad(format!("not a grasp record: {e}")))
    })
    .collect()
}

fn record_of_row(row: &parquet::record::Row) -> Result<GraspRecord, String> {
    let e = |x: parquet::errors::ParquetError| x.to_string();
    let list = |i: usize| -> Result<Vec<Field>, String> {
        Ok(row.get_list(i).map_err(e)?.elements().to_vec())
    };
    let floats = |i: usize| -> Result<Vec<f64>, String> {
        list(i)?
            .into_iter()
            .map(|f| match f {
                Field::Double(v) => Ok(v),
                other => Err(format!("column {i}: {other:?} is not a double")),
            })
            .collect()
    };
    let fixed = |i: usize, n: usize| -> Result<Vec<f64>, String> {
        let v = floats(i)?;
        if v.len() == n {
            Ok(v)
        } else {
            Err(format!("column {i}: {} values, expected {n}", v.len()))
        }
    };
    let triple = |v: &[f64]| -> [[f64; 3]; 3] {
        std::array::from_fn(|c| [v[3 * c], v[3 * c + 1], v[3 * c + 2]])
    };
    let faces: Vec<u32> = list(4)?
        .into_iter()
        .map(|f| match f {
            Field::Long(v) => u32::try_from(v).map_err(|x| x.to_string()),
            other => Err(format!("faces: {other:?}")),
        })
        .collect::<Result<_, _>>()?;
    let fingers: Vec<String> = list(7)?
        .into_iter()
        .map(|f| match f {
            Field::Str(s) => Ok(s),
            other => Err(format!("fingers: {other:?}")),
        })
        .collect::<Result<_, _>>()?;
    let optional_text = match row.get_column_iter().nth(2).map(|(_, f)| f) {
        Some(Field::Str(s)) => Some(s.clone()),
        _ => None,
    };
    let physics = match row.get_column_iter().nth(16).map(|(_, f)| f) {
        Some(Field::Bool(b)) => Some(*b),
        _ => None,
    };
    let optional_float = |i: usize| match row.get_column_iter().nth(i).map(|(_, f)| f) {
        Some(Field::Double(v)) => Some(*v),
        _ => None,
    };
    let wrist_q = fixed(10, 4)?;
    Ok(GraspRecord {
        object: row.get_string(0).map_err(e)?.clone(),
        source: row.get_string(1).map_err(e)?.clone(),
        mesh_sha256: optional_text,
        grasp: u32::try_from(row.get_long(3).map_err(e)?).map_err(|x| x.to_string())?,
        faces: faces
            .try_into()
            .map_err(|v: Vec<u32>| format!("{} faces", v.len()))?,
        contact_points: triple(&fixed(5, 9)?),
        contact_normals: triple(&fixed(6, 9)?),
        fingers: fingers
            .try_into()
            .map_err(|v: Vec<String>| format!("{} fingers", v.len()))?,
        q: floats(8)?,
        wrist_position: fixed(9, 3)?.try_into().expect("length checked"),
        wrist_quaternion: [wrist_q[0], wrist_q[1], wrist_q[2], wrist_q[3]],
        margin: row.get_double(11).map_err(e)?,
        epsilon: row.get_double(12).map_err(e)?,
        joint_limits: optional_float(13),
        clearance: optional_float(14),
        score: optional_float(15),
        physics_passed: physics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use grasp_testkit::ScratchDir;

    fn record(object: &str, grasp: u32, q_len: usize, physics: Option<bool>) -> GraspRecord {
        let x = f64::from(grasp) * 0.1;
        GraspRecord {
            object: object.into(),
            source: format!("/meshes/{object}.obj"),
            mesh_sha256: grasp
                .is_multiple_of(2)
                .then(|| format!("{:064x}", grasp + 7)),
            grasp,
            faces: [grasp, grasp + 1, grasp + 5],
            contact_points: [[x, 0.2, -0.3], [0.4, x, 0.6], [0.7, 0.8, x]],
            contact_normals: [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
            fingers: ["thumb".into(), "finger1".into(), "finger2".into()],
            q: (0..q_len).map(|k| k as f64 * 0.01 - x).collect(),
            wrist_position: [x, 1.5, -2.5],
            wrist_quaternion: [0.0, 0.0, x.sin(), x.cos()],
            margin: 0.02 + x,
            epsilon: 0.07,
            joint_limits: (grasp != 2).then_some(0.3),
            clearance: (grasp != 2).then_some(0.001),
            score: (grasp != 2).then_some(0.4 + x),
            physics_passed: physics,
        }
    }

    #[test]
    fn parquet_reads_back_what_was_written() {
        let d = ScratchDir::new("dataset-parquet");
        let records = vec![
            record("a", 0, 15, Some(true)),
            record("a", 1, 15, Some(false)),
            record("b", 2, 15, None),
            record("c", 3, 7, None),
        ];
        let p = d.join("g.parquet");
        write_parquet(&p, &records).unwrap();
        assert_eq!(read_parquet(&p).unwrap(), records);
        write_parquet(&p, &[]).unwrap();
        assert!(read_parquet(&p).unwrap().is_empty());
    }

    #[test]
    fn resume_drops_cut_lines_and_unsummarised_objects() {
        let d = ScratchDir::new("dataset-resume");
        let dir = d.join("ds");
        let (mut w, done) = DatasetWriter::open(&dir, false).unwrap();
        assert!(done.is_empty());
        let summary = |o: &str, n: usize| ObjectSummary {
            object: o.into(),
            source: o.into(),
            mesh_sha256: None,
            status: Some("feasible".into()),
            reason: None,
            grasps: n,
            physics_passed: None,
            candidates: 3,
            elapsed_ms: 1.0,
        };
        let a = vec![record("a", 0, 15, None), record("a", 1, 15, None)];
        w.write_object(&a, &summary("a", 2)).unwrap();
        drop(w);
        // A killed run: grasps of `b` written, its summary not, a cut line at the end.
        let mut f = OpenOptions::new()
            .append(true)
            .open(dir.join(GRASPS_JSONL))
            .unwrap();
        writeln!(
            f,
            "{}",
            serde_json::to_string(&record("b", 0, 15, None)).unwrap()
        )
        .unwrap();
        write!(f, "{{\"object\": \"b\", \"gra").unwrap();
        drop(f);
        let (w, done) = DatasetWriter::open(&dir, true).unwrap();
        assert_eq!(done, HashSet::from(["a".to_string()]));
        assert_eq!(w.finish().unwrap(), 2);
        let jsonl = read_grasps_jsonl(&dir.join(GRASPS_JSONL)).unwrap();
        let a_json: Vec<GraspRecord> =
            serde_json::from_value(serde_json::to_value(&a).unwrap()).unwrap();
        assert_eq!(jsonl, a_json);
        assert_eq!(read_parquet(&dir.join(GRASPS_PARQUET)).unwrap(), jsonl);
        assert_eq!(
            read_objects_jsonl(&dir.join(OBJECTS_JSONL)).unwrap().len(),
            1
        );
    }
}
