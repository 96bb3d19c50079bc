//! Statistics over a window of recorded frames: count, mean, median, p95, max and share of
//! the frame, per system, per stage and for the whole frame.

use super::{FrameProfile, ProfileHistory, SystemInfo};
use crate::stage::Stage;
use std::time::Duration;

/// Statistics of one timed thing over the window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Summary {
    /// Frames in which it ran.
    pub count: usize,
    /// Mean wall time.
    pub mean: Duration,
    /// Median (50th percentile, nearest rank).
    pub median: Duration,
    /// 95th percentile (nearest rank).
    pub p95: Duration,
    /// Largest.
    pub max: Duration,
    /// Its mean as a fraction of the mean frame time (0..1, 0 with no frames).
    pub share: f64,
}

impl Summary {
    /// Summarizes samples in nanoseconds; `frame_mean_ns` gives the share.
    pub fn from_ns(mut samples: Vec<u64>, frame_mean_ns: f64) -> Self {
        if samples.is_empty() {
            return Self::default();
        }
        samples.sort_unstable();
        let n = samples.len();
        let rank = |p: f64| samples[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
        let mean = samples.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
        Self {
            count: n,
            mean: Duration::from_nanos(mean.round() as u64),
            median: Duration::from_nanos(rank(0.5)),
            p95: Duration::from_nanos(rank(0.95)),
            max: Duration::from_nanos(samples[n - 1]),
            share: if frame_mean_ns > 0.0 {
                mean / frame_mean_ns
            } else {
                0.0
            },
        }
    }
}

/// A row of the profile table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// System name (short) or `[stage]` / `frame` for rollups.
    pub name: String,
    /// Full system name (same as `name` for rollups).
    pub full_name: String,
    /// Stage, `None` for the frame total.
    pub stage: Option<Stage>,
    /// Whether this is a stage rollup or frame total rather than a system.
    pub rollup: bool,
    /// The statistics.
    pub summary: Summary,
}

/// The profile over the frames in the history, as the API tests and reports read it.
#[derive(Debug, Clone)]
pub struct ProfileSummary<'a> {
    history: &'a ProfileHistory,
    systems: Vec<SystemInfo>,
    frame_mean_ns: f64,
}

impl<'a> ProfileSummary<'a> {
    /// A summary of `history`, whose samples index into `systems`.
    pub fn new(history: &'a ProfileHistory, systems: Vec<SystemInfo>) -> Self {
        let n = history.frames().len();
        let frame_mean_ns = if n == 0 {
            0.0
        } else {
            history.frames().map(|f| f.total_ns as f64).sum::<f64>() / n as f64
        };
        Self {
            history,
            systems,
            frame_mean_ns,
        }
    }

    /// The recorded frames, oldest first.
    pub fn frames(&self) -> impl ExactSizeIterator<Item = &'a FrameProfile> + DoubleEndedIterator {
        self.history.frames()
    }

    /// The systems, in registration order (the index a [`super::SystemSample`] refers to).
    pub fn systems(&self) -> &[SystemInfo] {
        &self.systems
    }

    /// The first system (in registration order) that `name` matches (see
    /// [`SystemInfo::matches`]), summarized.
    pub fn system(&self, name: &str) -> Option<Summary> {
        let index = self.systems.iter().position(|s| s.matches(name))?;
        Some(self.system_at(index))
    }

    /// The system with registration index `index`, summarized: per frame the sum of its
    /// runs (one per view pass for the view stages' systems).
    pub fn system_at(&self, index: usize) -> Summary {
        let samples = self
            .history
            .frames()
            .filter_map(|f| {
                let mut runs = f.systems.iter().filter(|s| s.system as usize == index);
                let first = runs.next()?.duration_ns;
                Some(first + runs.map(|s| s.duration_ns).sum::<u64>())
            })
            .collect();
        Summary::from_ns(samples, self.frame_mean_ns)
    }

    /// A stage's wall time (the span of its systems) per frame, summarized.
    pub fn stage(&self, stage: Stage) -> Summary {
        let samples = self
            .history
            .frames()
            .map(|f| f.stages[stage as usize])
            .filter(|s| s.start_ns != 0)
            .map(|s| s.span_ns)
            .collect();
        Summary::from_ns(samples, self.frame_mean_ns)
    }

    /// The whole frame's wall time, summarized.
    pub fn frame(&self) -> Summary {
        Summary::from_ns(
            self.history.frames().map(|f| f.total_ns).collect(),
            self.frame_mean_ns,
        )
    }

    /// Busy time of each worker thread in `stage`, summarized over frames:
    /// `(thread name, summary)`, sorted by thread name.
    pub fn workers(&self, stage: Stage) -> Vec<(String, Summary)> {
        let mut per_thread: Vec<(u32, Vec<u64>)> = Vec::new();
        for frame in self.history.frames() {
            for (thread, ns) in frame.worker_busy(stage) {
                match per_thread.iter_mut().find(|(t, _)| *t == thread) {
                    Some((_, v)) => v.push(ns),
                    None => per_thread.push((thread, vec![ns])),
                }
            }
        }
        let mut out: Vec<(String, Summary)> = per_thread
            .into_iter()
            .map(|(t, v)| {
                (
                    super::thread_name(t),
                    Summary::from_ns(v, self.frame_mean_ns),
                )
            })
            .collect();
        out.sort_by(|a, b| a.0.cmp(&b.0));
        out
    }

    /// The table's rows: for each stage its rollup followed by its systems, then the frame.
    pub fn rows(&self) -> Vec<Row> {
        let mut rows = Vec::new();
        for stage in Stage::ALL {
            rows.push(Row {
                name: format!("[{}]", stage.name()),
                full_name: format!("[{}]", stage.name()),
                stage: Some(stage),
                rollup: true,
                summary: self.stage(stage),
            });
            for (i, info) in self
                .systems
                .iter()
                .enumerate()
                .filter(|(_, s)| s.stage == stage)
            {
                rows.push(Row {
                    name: info.short_name.clone(),
                    full_name: info.name.clone(),
                    stage: Some(stage),
                    rollup: false,
                    summary: self.system_at(i),
                });
            }
        }
        rows.push(Row {
            name: "frame".into(),
            full_name: "frame".into(),
            stage: None,
            rollup: true,
            summary: self.frame(),
        });
        rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_statistics() {
        let s = Summary::from_ns((1..=100).map(|v| v * 1000).collect(), 100_000.0);
        assert_eq!(s.count, 100);
        assert_eq!(s.median, Duration::from_micros(50));
        assert_eq!(s.p95, Duration::from_micros(95));
        assert_eq!(s.max, Duration::from_micros(100));
        assert_eq!(s.mean, Duration::from_nanos(50_500));
        assert!((s.share - 0.505).abs() < 1e-9);
        assert_eq!(Summary::from_ns(vec![], 1.0), Summary::default());
        let one = Summary::from_ns(vec![7], 7.0);
        assert_eq!(
            (one.median, one.p95, one.max),
            (
                Duration::from_nanos(7),
                Duration::from_nanos(7),
                Duration::from_nanos(7)
            )
        );
    }
}
