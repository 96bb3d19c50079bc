//! `limner assemble`: merges a render directory's manifests and checks that together they
//! are the whole animation, once: every frame of the range listed by exactly one shard,
//! its file present, complete, and with the pixels its manifest recorded. With `check`,
//! a sample of frames is rendered again here and must hash the same, which makes the whole
//! farm's output verifiable from one machine (frames are deterministic, so any
//! difference means a different build, scene file, or a tampered or corrupt frame).

use super::manifest::Manifest;
use super::scene::Settings;
use super::store::{parse_frame_file_name, read_frame};
use super::{FarmError, Result};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// What to verify beyond the manifests and files.
#[derive(Debug, Clone, Copy, Default)]
pub struct CheckOptions {
    /// Re-render this many frames (spread over the range, first and last included) and
    /// compare their hashes; 0 for none.
    pub sample: usize,
    /// Worker threads of the CPU pipeline for the re-renders.
    pub threads: Option<usize>,
}

/// A frame listed by more than one manifest entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Duplicate {
    /// The frame.
    pub frame: u64,
    /// The manifests listing it (a manifest twice if it lists it twice).
    pub manifests: Vec<String>,
    /// Whether the entries' hashes differ.
    pub hashes_differ: bool,
}

/// A re-rendered sample frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Checked {
    /// The frame.
    pub frame: u64,
    /// The hash recorded by the farm.
    pub recorded: String,
    /// The hash of the frame rendered here.
    pub rendered: String,
}

/// What `assemble` found.
#[derive(Debug, Clone)]
pub struct Report {
    /// The render directory.
    pub dir: PathBuf,
    /// The settings all manifests share.
    pub settings: Settings,
    /// The manifests read, in file-name order.
    pub manifests: Vec<String>,
    /// Shard counts seen (more than one: manifests of an earlier split were left behind).
    pub shard_counts: BTreeSet<u32>,
    /// Shards of the (largest) count without a manifest.
    pub missing_shards: Vec<u32>,
    /// Frames of the range with a valid file, in order.
    pub frames: BTreeMap<u64, PathBuf>,
    /// Frames of the range no manifest lists, or whose file is gone, with why.
    pub missing: Vec<(u64, String)>,
    /// Frames listed more than once.
    pub duplicates: Vec<Duplicate>,
    /// Frames whose file does not decode, has the wrong size, or other pixels than its
    /// manifest recorded.
    pub mismatched: Vec<(u64, String)>,
    /// Entries for frames outside the range.
    pub outside: Vec<u64>,
    /// Frame files in the directory that no manifest lists.
    pub unlisted: Vec<u64>,
    /// The re-rendered samples.
    pub checked: Vec<Checked>,
}

impl Report {
    /// Whether the directory holds the whole range, once, untampered, and the samples
    /// re-rendered identically.
    pub fn ok(&self) -> bool {
        self.missing.is_empty()
            && self.duplicates.is_empty()
            && self.mismatched.is_empty()
            && self.outside.is_empty()
            && self.checked.iter().all(|c| c.recorded == c.rendered)
    }

    /// The re-rendered samples that differ.
    pub fn check_failures(&self) -> usize {
        self.checked
            .iter()
            .filter(|c| c.recorded != c.rendered)
            .count()
    }

    /// The problems counted in one line.
    pub fn summary(&self) -> String {
        format!(
            "{} of {} frames present, {} missing, {} duplicate, {} mismatched, {} outside the \
             range, {} of {} re-rendered samples differ",
            self.frames.len(),
            self.settings.frames.len(),
            self.missing.len(),
            self.duplicates.len(),
            self.mismatched.len(),
            self.outside.len(),
            self.check_failures(),
            self.checked.len()
        )
    }
}

/// Lists `frames`' list as `a, b, c..d` (runs joined), at most `limit` items.
fn runs(frames: impl IntoIterator<Item = u64>, limit: usize) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut run: Option<(u64, u64)> = None;
    let push = |(a, b): (u64, u64), parts: &mut Vec<String>| {
        parts.push(if a == b {
            a.to_string()
        } else {
            format!("{a}..={b}")
        })
    };
    for f in frames {
        run = match run {
            Some((a, b)) if f == b + 1 => Some((a, f)),
            Some(r) => {
                push(r, &mut parts);
                Some((f, f))
            }
            None => Some((f, f)),
        };
    }
    if let Some(r) = run {
        push(r, &mut parts);
    }
    let more = parts.len().saturating_sub(limit);
    parts.truncate(limit);
    if more > 0 {
        parts.push(format!("and {more} more"));
    }
    parts.join(", ")
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.settings;
        writeln!(
            f,
            "{}: {} at {}x{}, frames {} at {} fps ({}), {} manifest{}",
            self.dir.display(),
            s.source,
            s.width,
            s.height,
            s.frames,
            s.fps,
            s.backend,
            self.manifests.len(),
            if self.manifests.len() == 1 { "" } else { "s" }
        )?;
        if self.shard_counts.len() > 1 {
            writeln!(
                f,
                "warning: manifests of different shard counts {:?}: remove those of an earlier split",
                self.shard_counts
            )?;
        }
        if !self.missing_shards.is_empty() {
            writeln!(
                f,
                "no manifest for shard(s) {}",
                runs(self.missing_shards.iter().map(|&i| u64::from(i)), 20)
            )?;
        }
        if !self.missing.is_empty() {
            writeln!(
                f,
                "missing frames ({}): {}",
                self.missing.len(),
                runs(self.missing.iter().map(|m| m.0), 20)
            )?;
            for (frame, why) in self.missing.iter().filter(|m| !m.1.is_empty()).take(10) {
                writeln!(f, "  frame {frame}: {why}")?;
            }
        }
        for d in &self.duplicates {
            writeln!(
                f,
                "duplicate frame {}: listed in {}{}",
                d.frame,
                d.manifests.join(", "),
                if d.hashes_differ {
                    " with different hashes"
                } else {
                    " (same pixels)"
                }
            )?;
        }
        for (frame, why) in &self.mismatched {
            writeln!(f, "mismatched frame {frame}: {why}")?;
        }
        if !self.outside.is_empty() {
            writeln!(
                f,
                "entries outside the range {}: {}",
                s.frames,
                runs(self.outside.iter().copied(), 20)
            )?;
        }
        if !self.unlisted.is_empty() {
            writeln!(
                f,
                "note: frame files no manifest lists (ignored): {}",
                runs(self.unlisted.iter().copied(), 20)
            )?;
        }
        for c in &self.checked {
            writeln!(
                f,
                "check frame {}: {} (farm {}, here {})",
                c.frame,
                if c.recorded == c.rendered {
                    "identical"
                } else {
                    "DIFFERENT"
                },
                short(&c.recorded),
                short(&c.rendered)
            )?;
        }
        write!(
            f,
            "verdict: {} ({})",
            if self.ok() { "OK" } else { "FAILED" },
            self.summary()
        )
    }
}

/// The first 12 characters of a hash, enough to tell hashes apart in a report.
fn short(hash: &str) -> String {
    hash.chars().take(12).collect()
}

/// Up to `n` frames of `frames` spread evenly, the first and last included.
pub fn sample(frames: &[u64], n: usize) -> Vec<u64> {
    if n == 0 || frames.is_empty() {
        return Vec::new();
    }
    if n >= frames.len() {
        return frames.to_vec();
    }
    if n == 1 {
        return vec![frames[0]];
    }
    let last = frames.len() - 1;
    let mut picked: Vec<u64> = (0..n).map(|j| frames[j * last / (n - 1)]).collect();
    picked.dedup();
    picked
}

/// The manifests of `dir`, in shard order.
fn manifest_paths(dir: &Path) -> Result<Vec<(u32, PathBuf)>> {
    let entries = std::fs::read_dir(dir).map_err(|e| FarmError::io(dir, e))?;
    let mut paths = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| FarmError::io(dir, e))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if let Some(index) = name
            .strip_prefix("manifest-")
            .and_then(|n| n.strip_suffix(".json"))
            .and_then(|n| n.parse::<u32>().ok())
        {
            paths.push((index, entry.path()));
        }
    }
    paths.sort();
    Ok(paths)
}

/// Reads and verifies the render directory `dir`.
pub fn assemble(dir: &Path, options: CheckOptions) -> Result<Report> {
    let paths = manifest_paths(dir)?;
    if paths.is_empty() {
        return Err(FarmError::Usage(format!(
            "{} has no manifest-I.json files: is it a `limner render --frames ... -o DIR/` \
             directory?",
            dir.display()
        )));
    }
    let mut manifests = Vec::new();
    for (_, path) in &paths {
        manifests.push((path.clone(), Manifest::read(path)?));
    }
    let settings = manifests[0].1.settings.clone();
    for (path, m) in &manifests[1..] {
        if m.settings != settings {
            return Err(FarmError::Manifest {
                path: path.clone(),
                message: format!(
                    "belongs to another render than {} ({} at {}x{}, frames {}, {} fps): \
                     one directory holds one render",
                    manifests[0].0.display(),
                    m.settings.source,
                    m.settings.width,
                    m.settings.height,
                    m.settings.frames,
                    m.settings.fps
                ),
            });
        }
    }
    let name = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let shard_counts: BTreeSet<u32> = manifests.iter().map(|(_, m)| m.shard.count).collect();
    let count = shard_counts.last().copied().unwrap_or(1);
    let present: BTreeSet<u32> = manifests
        .iter()
        .filter(|(_, m)| m.shard.count == count)
        .map(|(_, m)| m.shard.index)
        .collect();
    let missing_shards = (0..count).filter(|i| !present.contains(i)).collect();

    // Every entry of every manifest, by frame.
    let mut listed: BTreeMap<u64, Vec<(String, &super::manifest::FrameEntry)>> = BTreeMap::new();
    let mut failures: BTreeMap<u64, String> = BTreeMap::new();
    let mut outside = Vec::new();
    for (path, m) in &manifests {
        for entry in &m.frames {
            if !(settings.frames.start..settings.frames.end).contains(&entry.frame) {
                outside.push(entry.frame);
            }
            listed
                .entry(entry.frame)
                .or_default()
                .push((name(path), entry));
        }
        for failed in &m.failed {
            failures.insert(
                failed.frame,
                format!("failed in {}: {}", name(path), failed.error),
            );
        }
    }
    let mut report = Report {
        dir: dir.to_owned(),
        settings: settings.clone(),
        manifests: manifests.iter().map(|(p, _)| name(p)).collect(),
        shard_counts,
        missing_shards,
        frames: BTreeMap::new(),
        missing: Vec::new(),
        duplicates: Vec::new(),
        mismatched: Vec::new(),
        outside,
        unlisted: Vec::new(),
        checked: Vec::new(),
    };
    let mut hashes = BTreeMap::new();
    for frame in settings.frames.iter() {
        let Some(entries) = listed.get(&frame) else {
            let why = failures.get(&frame).cloned().unwrap_or_default();
            report.missing.push((frame, why));
            continue;
        };
        if entries.len() > 1 {
            report.duplicates.push(Duplicate {
                frame,
                manifests: entries.iter().map(|(m, _)| m.clone()).collect(),
                hashes_differ: entries.iter().any(|(_, e)| e.sha256 != entries[0].1.sha256),
            });
        }
        let (manifest, entry) = &entries[0];
        if entry.file.contains(['/', '\\']) || entry.file.starts_with('.') {
            report
                .mismatched
                .push((frame, format!("{manifest} names the file {:?}", entry.file)));
            continue;
        }
        let path = dir.join(&entry.file);
        if !path.exists() {
            report.missing.push((
                frame,
                format!("{} (listed in {manifest}) is gone", entry.file),
            ));
            continue;
        }
        match read_frame(&path) {
            Err(e) => report.mismatched.push((frame, e.to_string())),
            Ok(decoded) => {
                let (w, h) = decoded.image.dimensions();
                if (w, h) != (settings.width, settings.height) {
                    report.mismatched.push((
                        frame,
                        format!(
                            "{} is {w}x{h}, expected {}x{}",
                            entry.file, settings.width, settings.height
                        ),
                    ));
                } else if decoded.sha256 != entry.sha256 {
                    report.mismatched.push((
                        frame,
                        format!(
                            "the pixels of {} hash to {}, {manifest} recorded {}",
                            entry.file, decoded.sha256, entry.sha256
                        ),
                    ));
                } else {
                    report.frames.insert(frame, path);
                    hashes.insert(frame, entry.sha256.clone());
                }
            }
        }
    }
    let entries = std::fs::read_dir(dir).map_err(|e| FarmError::io(dir, e))?;
    for entry in entries {
        let entry = entry.map_err(|e| FarmError::io(dir, e))?;
        if let Some(frame) = entry.file_name().to_str().and_then(parse_frame_file_name)
            && !listed.contains_key(&frame)
        {
            report.unlisted.push(frame);
        }
    }
    report.unlisted.sort_unstable();

    let valid: Vec<u64> = report.frames.keys().copied().collect();
    let picked = sample(&valid, options.sample);
    if !picked.is_empty() {
        let (mut app, mut timeline) = settings.build(options.threads)?;
        for frame in picked {
            let image = timeline.render(&mut app, frame)?;
            report.checked.push(Checked {
                frame,
                recorded: hashes[&frame].clone(),
                rendered: super::store::pixel_sha256(image.width(), image.height(), image.color()),
            });
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_spread_over_the_frames() {
        let frames: Vec<u64> = (10..58).collect();
        assert_eq!(sample(&frames, 0), Vec::<u64>::new());
        assert_eq!(sample(&frames, 1), [10]);
        assert_eq!(sample(&frames, 2), [10, 57]);
        assert_eq!(sample(&frames, 4), [10, 25, 41, 57]);
        assert_eq!(sample(&frames, 100), frames);
        assert_eq!(sample(&[], 3), Vec::<u64>::new());
    }

    #[test]
    fn runs_join_consecutive_frames() {
        assert_eq!(runs([1, 2, 3, 5, 7, 8], 10), "1..=3, 5, 7..=8");
        assert_eq!(runs([1, 3, 5, 7], 2), "1, 3, and 2 more");
        assert_eq!(runs([], 3), "");
    }
}
