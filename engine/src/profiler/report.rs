//! Reports of a [`ProfileSummary`]: a text table, CSV, and Chrome trace-event JSON (opens in
//! Perfetto or chrome://tracing, one track per thread, rayon workers included).

use super::summary::ProfileSummary;
use super::thread_name;
use crate::error::{LimnerError, Result};
use crate::pipeline::ShadowTiming;
use crate::stage::Stage;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn write_file(path: &Path, contents: &[u8]) -> Result<()> {
    std::fs::write(path, contents).map_err(|e| LimnerError::Io {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

/// How the reports name view pass `index`: its camera and target.
fn view_label(index: usize, view: &super::ViewProfile) -> String {
    let camera = view
        .camera
        .map_or_else(|| "no camera".to_string(), |c| format!("camera {c}"));
    let target = match view.target {
        crate::camera::CameraTarget::Frame => "frame".to_string(),
        crate::camera::CameraTarget::Texture(t) => format!("texture {}", t.index()),
    };
    format!("view {index}: {camera} -> {target}")
}

/// Track ids for the synthetic frame and stage tracks (real threads use small ids).
const FRAME_TRACK: u32 = 1_000_000;
const STAGE_TRACK: u32 = 1_000_001;

impl ProfileSummary<'_> {
    /// The table: system, stage, mean, p50, p95, max (ms) and % of frame; a rollup row per
    /// stage, its systems indented below it, and the frame total last.
    pub fn table(&self) -> String {
        let rows = self.rows();
        let width = rows
            .iter()
            .map(|r| r.name.len() + 2)
            .max()
            .unwrap_or(6)
            .max(6);
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:<width$}  {:<13} {:>9} {:>9} {:>9} {:>9} {:>8}",
            "system", "stage", "mean ms", "p50 ms", "p95 ms", "max ms", "% frame"
        );
        for r in rows {
            let name = if r.rollup {
                r.name.clone()
            } else {
                format!("  {}", r.name)
            };
            let stage = r.stage.map_or("", Stage::name);
            let s = r.summary;
            let _ = writeln!(
                out,
                "{name:<width$}  {stage:<13} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>7.1}%",
                ms(s.mean),
                ms(s.median),
                ms(s.p95),
                ms(s.max),
                100.0 * s.share
            );
        }
        let _ = writeln!(out, "({} frames)", self.frames().len());
        out
    }

    /// Per view pass (by its index in the frame) and its shadow views: mean wall time, mean
    /// triangles rasterized, fragments tested and fragments that passed the depth test;
    /// for shadow views the workers' busy time projecting and rasterizing them and their
    /// triangles and texels tested and written (on the GPU backend: the CPU time preparing
    /// the view and its depth pass's device time, or its encoding time where the device has
    /// no timestamp queries, as a note under the table says; no texels tested). Empty for
    /// frames of one view without shadows.
    pub fn views_table(&self) -> String {
        let frames: Vec<_> = self.frames().collect();
        let passes = frames.iter().map(|f| f.views.len()).max().unwrap_or(0);
        let shadowed = frames
            .iter()
            .any(|f| f.views.iter().any(|v| !v.shadow_views.is_empty()));
        let mut out = String::new();
        if passes < 2 && !shadowed {
            return out;
        }
        let _ = writeln!(
            out,
            "{:<44} {:>9} {:>12} {:>12} {:>12}",
            "view", "mean ms", "triangles", "fragments", "passed"
        );
        // Which clocks timed the shadow views (a note under the table for the GPU's).
        let (mut device, mut encoding) = (false, false);
        let mean = |values: &mut dyn Iterator<Item = u64>| {
            let (sum, n) = values.fold((0u128, 0u64), |(s, n), v| (s + u128::from(v), n + 1));
            if n == 0 { 0.0 } else { sum as f64 / n as f64 }
        };
        for i in 0..passes {
            let views: Vec<_> = frames.iter().filter_map(|f| f.views.get(i)).collect();
            let Some(last) = views.last() else { continue };
            let _ = writeln!(
                out,
                "{:<44} {:>9.3} {:>12.0} {:>12.0} {:>12.0}",
                view_label(i, last),
                mean(&mut views.iter().map(|v| v.time_ns)) / 1e6,
                mean(&mut views.iter().map(|v| v.counters.triangles_rasterized)),
                mean(&mut views.iter().map(|v| v.counters.fragments_tested)),
                mean(&mut views.iter().map(|v| v.counters.fragments_passed)),
            );
            let shadows = views
                .iter()
                .map(|v| v.shadow_views.len())
                .max()
                .unwrap_or(0);
            for k in 0..shadows {
                let of: Vec<_> = views.iter().filter_map(|v| v.shadow_views.get(k)).collect();
                let Some(s) = of.last() else { continue };
                let name = format!("  shadow {k}: light {} ({}²)", s.light, s.size);
                let _ = writeln!(
                    out,
                    "{name:<44} {:>9.3} {:>12.0} {:>12.0} {:>12.0}",
                    mean(&mut of.iter().map(|s| s.projection_ns + s.rasterization_ns)) / 1e6,
                    mean(&mut of.iter().map(|s| s.triangles)),
                    mean(&mut of.iter().map(|s| s.fragments)),
                    mean(&mut of.iter().map(|s| s.fragments_passed)),
                );
                device |= s.timing == ShadowTiming::DeviceTimestamps;
                encoding |= s.timing == ShadowTiming::Encoding;
            }
        }
        if device {
            let _ = writeln!(
                out,
                "(GPU shadow views: CPU time preparing them + their depth passes' device time, from timestamp queries)"
            );
        }
        if encoding {
            let _ = writeln!(
                out,
                "(GPU shadow views: CPU time preparing them and recording their depth passes; the device has no timestamp queries)"
            );
        }
        out
    }

    /// CSV with one row per frame total, view pass, shadow view, stage (per view), system and
    /// worker task: `frame,kind,stage,name,thread,start_ms,duration_ms` (start relative to
    /// the frame's; views and shadow views have none, their duration is the pass's wall
    /// time and the shadow view's busy time).
    pub fn csv(&self) -> String {
        let mut out = String::from("frame,kind,stage,name,thread,start_ms,duration_ms\n");
        let rel = |frame_start: u64, t: u64| t.saturating_sub(frame_start) as f64 / 1e6;
        for f in self.frames() {
            let _ = writeln!(
                out,
                "{},frame,,frame,,0.000000,{:.6}",
                f.frame,
                f.total_ns as f64 / 1e6
            );
            for (i, view) in f.views.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "{},view,,{},,,{:.6}",
                    f.frame,
                    view_label(i, view).replace(',', ";"),
                    view.time_ns as f64 / 1e6
                );
                for (k, shadow) in view.shadow_views.iter().enumerate() {
                    let _ = writeln!(
                        out,
                        "{},shadow_view,,view {i} shadow {k} (light {}),,,{:.6}",
                        f.frame,
                        shadow.light,
                        (shadow.projection_ns + shadow.rasterization_ns) as f64 / 1e6
                    );
                }
                for stage in Stage::ALL {
                    let s = view.stages[stage as usize];
                    if s.start_ns != 0 {
                        let _ = writeln!(
                            out,
                            "{},stage,{},{},,{:.6},{:.6}",
                            f.frame,
                            stage.name(),
                            stage.name(),
                            rel(f.start_ns, s.start_ns),
                            s.span_ns as f64 / 1e6
                        );
                    }
                }
            }
            for s in &f.systems {
                let info = &self.systems()[s.system as usize];
                let _ = writeln!(
                    out,
                    "{},system,{},{},{},{:.6},{:.6}",
                    f.frame,
                    info.stage.name(),
                    info.name.replace(',', ";"),
                    thread_name(s.thread).replace(',', ";"),
                    rel(f.start_ns, s.start_ns),
                    s.duration_ns as f64 / 1e6
                );
            }
            for t in &f.tasks {
                let _ = writeln!(
                    out,
                    "{},task,{},{},{},{:.6},{:.6}",
                    f.frame,
                    t.stage.name(),
                    t.stage.name(),
                    thread_name(t.thread).replace(',', ";"),
                    rel(f.start_ns, t.start_ns),
                    t.duration_ns as f64 / 1e6
                );
            }
        }
        out
    }

    /// Chrome trace-event JSON: complete (`"ph": "X"`) events for every frame, stage, system
    /// and worker task, with thread-name metadata so each thread gets its own named track.
    pub fn chrome_trace(&self) -> Value {
        let us = |ns: u64| ns as f64 / 1e3;
        let mut events = Vec::new();
        let mut threads = std::collections::BTreeSet::new();
        for f in self.frames() {
            events.push(json!({
                "name": format!("frame {}", f.frame), "cat": "frame", "ph": "X",
                "ts": us(f.start_ns), "dur": us(f.total_ns), "pid": 1, "tid": FRAME_TRACK,
                "args": { "frame": f.frame, "counters": format!("{:?}", f.counters) },
            }));
            for (i, view) in f.views.iter().enumerate() {
                for stage in Stage::ALL {
                    let s = view.stages[stage as usize];
                    if s.start_ns != 0 {
                        events.push(json!({
                            "name": stage.name(), "cat": "stage", "ph": "X",
                            "ts": us(s.start_ns), "dur": us(s.span_ns), "pid": 1, "tid": STAGE_TRACK,
                            "args": { "frame": f.frame, "view": view_label(i, view) },
                        }));
                    }
                }
            }
            for s in &f.systems {
                let info = &self.systems()[s.system as usize];
                threads.insert(s.thread);
                events.push(json!({
                    "name": info.short_name, "cat": "system", "ph": "X",
                    "ts": us(s.start_ns), "dur": us(s.duration_ns), "pid": 1, "tid": s.thread,
                    "args": { "frame": f.frame, "stage": info.stage.name(), "system": info.name },
                }));
            }
            for t in &f.tasks {
                threads.insert(t.thread);
                events.push(json!({
                    "name": format!("{} task", t.stage.name()), "cat": "task", "ph": "X",
                    "ts": us(t.start_ns), "dur": us(t.duration_ns), "pid": 1, "tid": t.thread,
                    "args": { "frame": f.frame, "stage": t.stage.name() },
                }));
            }
        }
        let meta = |tid: u32, name: String| json!({ "name": "thread_name", "ph": "M", "pid": 1, "tid": tid, "args": { "name": name } });
        events.push(
            json!({ "name": "process_name", "ph": "M", "pid": 1, "args": { "name": "limner" } }),
        );
        events.push(meta(FRAME_TRACK, "frames".into()));
        events.push(meta(STAGE_TRACK, "stages".into()));
        for t in threads {
            events.push(meta(t, thread_name(t)));
        }
        json!({ "traceEvents": events, "displayTimeUnit": "ms" })
    }

    /// Writes [`ProfileSummary::csv`] to a file.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        write_file(path.as_ref(), self.csv().as_bytes())
    }

    /// Writes [`ProfileSummary::chrome_trace`] to a file.
    pub fn write_chrome_trace(&self, path: impl AsRef<Path>) -> Result<()> {
        write_file(path.as_ref(), self.chrome_trace().to_string().as_bytes())
    }
}
