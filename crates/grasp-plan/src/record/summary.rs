//! Reading an MCAP file back: channels, counts, attachments, metadata, final metrics.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::records::Record;

use super::TOPIC_METRICS;
use super::metrics::Metrics;
use crate::error::PlanError;

/// One channel of an MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSummary {
    /// Topic, e.g. `/tf`.
    pub topic: String,
    /// Schema name, e.g. `foxglove.FrameTransforms` (empty for a channel without schema).
    pub schema_name: String,
    /// Schema encoding, e.g. `protobuf` or `jsonschema` (empty without schema).
    pub schema_encoding: String,
    /// Message encoding, e.g. `protobuf` or `json`.
    pub message_encoding: String,
    /// Messages on the channel.
    pub message_count: u64,
    /// Bytes of message data on the channel, before chunk compression.
    pub message_bytes: u64,
}

/// One attachment of an MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AttachmentSummary {
    /// File name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size (bytes).
    pub size: usize,
}

/// What [`read_summary`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct McapSummary {
    /// Channels, sorted by topic.
    pub channels: Vec<ChannelSummary>,
    /// Attachments in file order.
    pub attachments: Vec<AttachmentSummary>,
    /// Metadata records in file order: name and key/value pairs (sorted by key).
    pub metadata: Vec<(String, Vec<(String, String)>)>,
    /// All messages.
    pub message_count: u64,
    /// Log time of the first and last message (ns), `None` without messages.
    pub time_range: Option<(u64, u64)>,
    /// The last message on `/metrics` (largest log time), decoded; `None` without one.
    pub final_metrics: Option<Metrics>,
}

/// Reads an MCAP file completely and summarises it. Works on any MCAP (indexed or not,
/// compressed with zstd or lz4); `final_metrics` needs a grasp-rs `/metrics` channel.
///
/// Errors: [`PlanError::Io`] for a file that cannot be read, is not MCAP, is truncated or
/// corrupt, or whose last `/metrics` message does not decode.
pub fn read_summary(path: &Path) -> Result<McapSummary, PlanError> {
    let io_err = |reason: String| PlanError::Io {
        path: path.display().to_string(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| io_err(e.to_string()))?;

    // Records in chunks and outside them; the summary section repeats schemas and
    // channels, so they are keyed by id.
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut channels: BTreeMap<u16, mcap::records::Channel> = BTreeMap::new();
    // Per channel id: message count and bytes.
    let mut counts: BTreeMap<u16, (u64, u64)> = BTreeMap::new();
    let mut attachments = Vec::new();
    let mut metadata = Vec::new();
    let mut message_count = 0u64;
    let mut time_range: Option<(u64, u64)> = None;
    let mut last_metrics: Option<(u64, Vec<u8>)> = None;

    let records = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| io_err(e.to_string()))?;
    for record in records {
        match record.map_err(|e| io_err(format!("not a valid MCAP file: {e}")))? {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(c) => {
                channels.insert(c.id, c);
            }
            Record::Message { header, data } => {
                message_count += 1;
                let entry = counts.entry(header.channel_id).or_default();
                entry.0 += 1;
                entry.1 += data.len() as u64;
                let t = header.log_time;
                time_range = Some(match time_range {
                    None => (t, t),
                    Some((a, b)) => (a.min(t), b.max(t)),
                });
                let is_metrics = channels
                    .get(&header.channel_id)
                    .is_some_and(|c| c.topic == TOPIC_METRICS);
                if is_metrics && last_metrics.as_ref().is_none_or(|(lt, _)| t >= *lt) {
                    last_metrics = Some((t, data.into_owned()));
                }
            }
            Record::Attachment { header, data, .. } => attachments.push(AttachmentSummary {
                name: header.name,
                media_type: header.media_type,
                size: data.len(),
            }),
            Record::Metadata(m) => metadata.push((m.name, m.metadata.into_iter().collect())),
            _ => {}
        }
    }

    let mut channel_list: Vec<ChannelSummary> = channels
        .iter()
        .map(|(id, c)| {
            let (schema_name, schema_encoding) =
                schemas.get(&c.schema_id).cloned().unwrap_or_default();
            ChannelSummary {
                topic: c.topic.clone(),
                schema_name,
                schema_encoding,
                message_encoding: c.message_encoding.clone(),
                message_count: counts.get(id).map_or(0, |c| c.0),
                message_bytes: counts.get(id).map_or(0, |c| c.1),
            }
        })
        .collect();
    channel_list.sort_by(|a, b| a.topic.cmp(&b.topic));

    let final_metrics = match last_metrics {
        None => None,
        Some((_, data)) => Some(
            serde_json::from_slice::<Metrics>(&data)
                .map_err(|e| io_err(format!("last {TOPIC_METRICS} message: {e}")))?,
        ),
    };
    Ok(McapSummary {
        channels: channel_list,
        attachments,
        metadata,
        message_count,
        time_range,
        final_metrics,
    })
}
