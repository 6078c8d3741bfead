//! `grasp replay-summary FILE.mcap`: what an MCAP recording holds, without opening Foxglove.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use grasp_plan::record::{McapSummary, read_summary};

/// Arguments of `grasp replay-summary`.
#[derive(Debug, Args)]
pub struct ReplaySummaryArgs {
    /// The MCAP file, e.g. `grasp.mcap` written by `grasp plan`.
    pub file: PathBuf,
}

/// Longest metadata value printed in full; longer ones are cut (the file keeps them whole).
const MAX_VALUE_CHARS: usize = 100;

impl ReplaySummaryArgs {
    /// Reads the file and prints channels, schema names, message counts, attachments,
    /// metadata and the final `/metrics` message.
    pub fn run(self) -> anyhow::Result<()> {
        // The error names the file already.
        let summary = read_summary(&self.file)?;
        print!("{}", render(&self.file.display().to_string(), &summary));
        Ok(())
    }
}

fn seconds(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

fn shorten(value: &str) -> String {
    let mut chars = value.chars();
    let head: String = chars.by_ref().take(MAX_VALUE_CHARS).collect();
    if chars.next().is_some() {
        format!("{head}… ({} chars)", value.chars().count())
    } else {
        head
    }
}

/// The text printed for `summary` of `file`.
fn render(file: &str, s: &McapSummary) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = match s.time_range {
        Some((a, b)) => writeln!(
            out,
            "{file}: {} messages, log time {} s to {} s",
            s.message_count,
            seconds(a),
            seconds(b)
        ),
        None => writeln!(out, "{file}: no messages"),
    };
    let width = s.channels.iter().map(|c| c.topic.len()).max().unwrap_or(0);
    let schema_width = s
        .channels
        .iter()
        .map(|c| c.schema_name.len())
        .max()
        .unwrap_or(0);
    let _ = writeln!(out, "channels ({}):", s.channels.len());
    for c in &s.channels {
        let schema = if c.schema_name.is_empty() {
            "(no schema)"
        } else {
            &c.schema_name
        };
        let _ = writeln!(
            out,
            "  {:width$}  {:schema_width$}  {:>6} messages  {:>9.1} kB  ({})",
            c.topic,
            schema,
            c.message_count,
            c.message_bytes as f64 / 1e3,
            c.message_encoding
        );
    }
    let _ = writeln!(out, "attachments ({}):", s.attachments.len());
    for a in &s.attachments {
        let _ = writeln!(out, "  {}  {}  {} bytes", a.name, a.media_type, a.size);
    }
    let _ = writeln!(out, "metadata ({}):", s.metadata.len());
    for (name, pairs) in &s.metadata {
        let _ = writeln!(out, "  {name}");
        for (k, v) in pairs {
            let _ = writeln!(out, "    {k} = {}", shorten(v));
        }
    }
    match &s.final_metrics {
        None => {
            let _ = writeln!(out, "final metrics: none (no /metrics messages)");
        }
        Some(m) => {
            let _ = writeln!(
                out,
                "final metrics (iteration {}, round {}, iteration {} in round):",
                m.iteration, m.round, m.iteration_in_round
            );
            let _ = writeln!(
                out,
                "  wrist position      {:.6} {:.6} {:.6} m",
                m.wrist_x, m.wrist_y, m.wrist_z
            );
            let _ = writeln!(
                out,
                "  wrist roll/pitch/yaw {:.6} {:.6} {:.6} rad",
                m.roll, m.pitch, m.yaw
            );
            let _ = writeln!(out, "  collisions          {}", m.collisions);
            let _ = writeln!(out, "  max penetration     {:.3e} m", m.max_penetration);
            let _ = writeln!(out, "  fingertip error     {:.3e} m", m.fingertip_error);
            let _ = writeln!(out, "  |tau|               {:.6} N m", m.torque_norm);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use grasp_plan::record::{AttachmentSummary, ChannelSummary, Metrics};

    #[test]
    fn render_lists_channels_attachments_metadata_and_metrics() {
        let s = McapSummary {
            channels: vec![ChannelSummary {
                topic: "/tf".into(),
                schema_name: "foxglove.FrameTransforms".into(),
                schema_encoding: "protobuf".into(),
                message_encoding: "protobuf".into(),
                message_count: 42,
                message_bytes: 12_345,
            }],
            attachments: vec![AttachmentSummary {
                name: "robot.urdf".into(),
                media_type: "application/xml".into(),
                size: 123,
            }],
            metadata: vec![(
                "grasp-rs".into(),
                vec![
                    ("status".into(), "feasible".into()),
                    ("settings".into(), "x".repeat(150)),
                ],
            )],
            message_count: 42,
            time_range: Some((1_000_000_000, 3_050_000_000)),
            final_metrics: Some(Metrics {
                iteration: 41,
                round: 1,
                iteration_in_round: 20,
                wrist_x: 0.5,
                wrist_y: -0.25,
                wrist_z: 0.125,
                roll: 0.0,
                pitch: 0.1,
                yaw: 0.2,
                collisions: 0,
                max_penetration: 0.0,
                fingertip_error: 1e-4,
                torque_norm: 2.5,
            }),
        };
        let text = render("run.mcap", &s);
        assert!(text.contains("run.mcap: 42 messages, log time 1.000000000 s to 3.050000000 s"));
        assert!(
            text.contains(
                "/tf  foxglove.FrameTransforms      42 messages       12.3 kB  (protobuf)"
            )
        );
        assert!(text.contains("robot.urdf  application/xml  123 bytes"));
        assert!(text.contains("status = feasible"));
        assert!(text.contains("… (150 chars)"));
        assert!(text.contains("iteration 41, round 1, iteration 20 in round"));
        assert!(text.contains("0.500000 -0.250000 0.125000 m"));
    }
}
