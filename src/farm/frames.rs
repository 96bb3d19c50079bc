//! Frame ranges, shards, and which shard a scheduler's array task is.
//!
//! Shards are **contiguous chunks**: shard `i` of `n` over `len` frames starting at `a`
//! renders `a + ⌊i·len/n⌋ .. a + ⌊(i+1)·len/n⌋`. Chunks, not round-robin, because a scene
//! whose animation integrates over time (a `Spin`) must replay the frames before a
//! shard's first one: with chunks each task replays once, with round-robin it would
//! replay nearly the whole animation. Chunk sizes differ by at most one frame; with more
//! shards than frames, some shards are empty (they succeed and write an empty manifest).

use super::{FarmError, Result};
use std::ops::Range;

/// A half-open range of frame numbers `start..end` (frame `k` shows the scene at
/// `time + k / fps`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FrameRange {
    /// First frame.
    pub start: u64,
    /// One past the last frame.
    pub end: u64,
}

impl FrameRange {
    /// Number of frames.
    pub fn len(&self) -> u64 {
        self.end - self.start
    }

    /// Whether the range has no frames (never true for a parsed range).
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }

    /// The frame numbers.
    pub fn iter(&self) -> Range<u64> {
        self.start..self.end
    }
}

impl std::fmt::Display for FrameRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

impl std::str::FromStr for FrameRange {
    type Err = FarmError;

    /// `N` (frames `0..N`, the older form), `A..B` (B excluded) or `A..=B` (B included).
    fn from_str(s: &str) -> Result<Self> {
        let invalid = |reason: &str| FarmError::InvalidFrames {
            value: s.to_owned(),
            reason: reason.to_owned(),
        };
        let number = |v: &str| {
            v.trim()
                .parse::<u64>()
                .map_err(|e| invalid(&format!("{v:?}: {e}")))
        };
        let (start, end) = if let Some((a, b)) = s.split_once("..=") {
            let b = number(b)?;
            (
                number(a)?,
                b.checked_add(1).ok_or_else(|| invalid("too large"))?,
            )
        } else if let Some((a, b)) = s.split_once("..") {
            (number(a)?, number(b)?)
        } else {
            (0, number(s)?)
        };
        if end <= start {
            return Err(invalid("the range has no frames"));
        }
        Ok(Self { start, end })
    }
}

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// Which shard, `0..count`.
    pub index: u32,
    /// How many shards the range is split into.
    pub count: u32,
}

impl Shard {
    /// The whole range in one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`; `index < count`.
    pub fn new(index: u32, count: u32) -> Result<Self> {
        if count == 0 || index >= count {
            return Err(FarmError::InvalidShard {
                value: format!("{index}/{count}"),
                reason: if count == 0 {
                    "there must be at least one shard".into()
                } else {
                    format!("the index must be below the count {count}")
                },
            });
        }
        Ok(Self { index, count })
    }

    /// This shard's contiguous chunk of `range` (possibly empty).
    pub fn frames(&self, range: FrameRange) -> FrameRange {
        let len = u128::from(range.len());
        let bound = |i: u32| range.start + (u128::from(i) * len / u128::from(self.count)) as u64;
        FrameRange {
            start: bound(self.index),
            end: bound(self.index + 1),
        }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = FarmError;

    /// `I/N`.
    fn from_str(s: &str) -> Result<Self> {
        let invalid = |reason: String| FarmError::InvalidShard {
            value: s.to_owned(),
            reason,
        };
        let (i, n) = s.split_once('/').ok_or_else(|| invalid("no '/'".into()))?;
        let parse = |v: &str| {
            v.trim()
                .parse::<u32>()
                .map_err(|e| invalid(format!("{v:?}: {e}")))
        };
        let (index, count) = (parse(i)?, parse(n)?);
        Self::new(index, count).map_err(|_| {
            invalid(if count == 0 {
                "there must be at least one shard".into()
            } else {
                format!("the index must be below the count {count}")
            })
        })
    }
}

/// Where a task's shard came from (printed, so a farm log says why it rendered what).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSource {
    /// `--shard I/N`.
    Option,
    /// Slurm's `SLURM_ARRAY_TASK_*` variables.
    Slurm,
    /// Kubernetes' `JOB_COMPLETION_INDEX` with `--shards N`.
    Kubernetes,
    /// No shard given and no scheduler variables: the whole range.
    Whole,
}

impl std::fmt::Display for ShardSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ShardSource::Option => "--shard",
            ShardSource::Slurm => "SLURM_ARRAY_TASK_ID",
            ShardSource::Kubernetes => "JOB_COMPLETION_INDEX",
            ShardSource::Whole => "no shard given",
        })
    }
}

/// Which shard this process renders, in this order of precedence:
///
/// 1. `--shard I/N` (`option`), whatever the environment says;
/// 2. Slurm: `SLURM_ARRAY_TASK_ID`. With `--shards N` (`shards`), the task id is the shard
///    index and `N` the count, so re-submitting some ids (`sbatch --array=1,3`) re-renders
///    exactly those shards. Without it, the index is `ID − SLURM_ARRAY_TASK_MIN` and the
///    count `SLURM_ARRAY_TASK_COUNT` (or `MAX − MIN + 1`): the array must be a dense range;
/// 3. Kubernetes: `JOB_COMPLETION_INDEX` as the index, with `--shards N` as the count;
/// 4. otherwise the whole range (`--shards` alone is an error: it names no index).
///
/// `env` looks a variable up (`std::env::var` in the binary; a map in tests). Empty
/// values count as unset.
pub fn resolve(
    option: Option<Shard>,
    shards: Option<u32>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<(Shard, ShardSource)> {
    if let Some(shard) = option {
        if shards.is_some_and(|n| n != shard.count) {
            return Err(FarmError::Usage(format!(
                "--shard {shard} and --shards {} disagree on the shard count",
                shards.unwrap_or_default()
            )));
        }
        return Ok((shard, ShardSource::Option));
    }
    if shards == Some(0) {
        return Err(FarmError::Usage("--shards must be at least 1".to_owned()));
    }
    let get = |var: &'static str| -> Option<(&'static str, String)> {
        env(var)
            .map(|v| v.trim().to_owned())
            .filter(|v| !v.is_empty())
            .map(|v| (var, v))
    };
    let number = |(var, value): (&'static str, String)| -> Result<u32> {
        value.parse().map_err(|e| FarmError::Environment {
            var,
            reason: format!("not a task number: {e}"),
            value,
        })
    };
    let out_of_range = |var: &'static str, value: String, reason: String| FarmError::Environment {
        var,
        value,
        reason,
    };
    if let Some(id_var) = get("SLURM_ARRAY_TASK_ID") {
        let id_text = id_var.1.clone();
        let id = number(id_var)?;
        if let Some(count) = shards {
            let shard = Shard::new(id, count).map_err(|_| {
                out_of_range(
                    "SLURM_ARRAY_TASK_ID",
                    id_text,
                    format!("with --shards {count} the task id is the shard index, below {count}"),
                )
            })?;
            return Ok((shard, ShardSource::Slurm));
        }
        let min = get("SLURM_ARRAY_TASK_MIN")
            .map(number)
            .transpose()?
            .unwrap_or(0);
        let count = match get("SLURM_ARRAY_TASK_COUNT") {
            Some(v) => number(v)?,
            None => match get("SLURM_ARRAY_TASK_MAX") {
                Some(max_var) => {
                    let max_text = max_var.1.clone();
                    let max = number(max_var)?;
                    if max < min {
                        return Err(out_of_range(
                            "SLURM_ARRAY_TASK_MAX",
                            max_text,
                            format!("below SLURM_ARRAY_TASK_MIN={min}"),
                        ));
                    }
                    max - min + 1
                }
                None => {
                    return Err(out_of_range(
                        "SLURM_ARRAY_TASK_ID",
                        id_text,
                        "neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX is set: \
                         pass --shards N or --shard I/N"
                            .into(),
                    ));
                }
            },
        };
        let index = id.checked_sub(min).ok_or_else(|| {
            out_of_range(
                "SLURM_ARRAY_TASK_ID",
                id_text.clone(),
                format!("below SLURM_ARRAY_TASK_MIN={min}"),
            )
        })?;
        let shard = Shard::new(index, count).map_err(|_| {
            out_of_range(
                "SLURM_ARRAY_TASK_ID",
                id_text,
                format!(
                    "task {index} of an array of {count} from {min}: the array is not a dense \
                     range (a step or a list); pass --shards N to use the ids as shard indices"
                ),
            )
        })?;
        return Ok((shard, ShardSource::Slurm));
    }
    if let Some(index_var) = get("JOB_COMPLETION_INDEX") {
        let index_text = index_var.1.clone();
        let index = number(index_var)?;
        let count = shards.ok_or_else(|| {
            out_of_range(
                "JOB_COMPLETION_INDEX",
                index_text.clone(),
                "Kubernetes does not say how many indices there are: pass --shards N \
                 (the Job's completions)"
                    .into(),
            )
        })?;
        let shard = Shard::new(index, count).map_err(|_| {
            out_of_range(
                "JOB_COMPLETION_INDEX",
                index_text,
                format!("must be below --shards {count}"),
            )
        })?;
        return Ok((shard, ShardSource::Kubernetes));
    }
    if let Some(n) = shards {
        return Err(FarmError::Usage(format!(
            "--shards {n} needs a task index from SLURM_ARRAY_TASK_ID or \
             JOB_COMPLETION_INDEX, and neither is set; use --shard I/{n}"
        )));
    }
    Ok((Shard::WHOLE, ShardSource::Whole))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn every_frame_is_in_exactly_one_shard_for_every_split() {
        for start in [0u64, 7] {
            for len in 1..=40u64 {
                let range = FrameRange {
                    start,
                    end: start + len,
                };
                for count in 1..=50u32 {
                    let mut seen = vec![0u32; len as usize];
                    let mut next = range.start;
                    let mut sizes = Vec::new();
                    for index in 0..count {
                        let part = Shard::new(index, count).unwrap().frames(range);
                        // Contiguous and in order: each shard starts where the last ended.
                        assert_eq!(part.start, next, "{index}/{count} of {range}");
                        assert!(part.end >= part.start);
                        next = part.end;
                        sizes.push(part.len());
                        for f in part.iter() {
                            seen[(f - start) as usize] += 1;
                        }
                    }
                    assert_eq!(next, range.end);
                    assert!(seen.iter().all(|&c| c == 1), "{count} shards of {range}");
                    let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                    assert!(hi - lo <= 1, "{count} shards of {range}: sizes {sizes:?}");
                    if u64::from(count) > len {
                        assert_eq!(
                            sizes.iter().filter(|&&s| s == 0).count() as u64,
                            u64::from(count) - len
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn shards_of_the_largest_ranges_do_not_overflow() {
        let range = FrameRange {
            start: 0,
            end: u64::MAX,
        };
        let last = Shard::new(u32::MAX - 1, u32::MAX).unwrap().frames(range);
        assert_eq!(last.end, u64::MAX);
        assert!(last.start < last.end);
    }

    #[test]
    fn frame_ranges_parse_in_three_forms() {
        let r = |s: &str| s.parse::<FrameRange>();
        assert_eq!(r("48").unwrap(), FrameRange { start: 0, end: 48 });
        assert_eq!(r("12..24").unwrap(), FrameRange { start: 12, end: 24 });
        assert_eq!(r("12..=23").unwrap(), FrameRange { start: 12, end: 24 });
        for bad in [
            "0", "5..5", "6..2", "a..3", "..4", "1..", "-1..3", "x", "3..=2",
        ] {
            let e = r(bad).unwrap_err().to_string();
            assert!(e.contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn shards_parse_and_reject_out_of_range_indices() {
        assert_eq!(
            "3/4".parse::<Shard>().unwrap(),
            Shard { index: 3, count: 4 }
        );
        for bad in ["4/4", "0/0", "1", "a/2", "1/b", "-1/2"] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn the_option_wins_over_every_environment_variable() {
        let all = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("JOB_COMPLETION_INDEX", "1"),
        ]);
        let shard = Shard::new(0, 3).unwrap();
        assert_eq!(
            resolve(Some(shard), None, &all).unwrap(),
            (shard, ShardSource::Option)
        );
        assert!(resolve(Some(shard), Some(5), &all).is_err());
    }

    #[test]
    fn slurm_arrays_give_index_and_count() {
        // sbatch --array=0-3
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            resolve(None, None, &e).unwrap(),
            (Shard { index: 2, count: 4 }, ShardSource::Slurm)
        );
        // sbatch --array=1-4: ids from 1, shards from 0.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            resolve(None, None, &e).unwrap().0,
            Shard { index: 3, count: 4 }
        );
        // Without COUNT (older Slurm): MAX − MIN + 1.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
            ("SLURM_ARRAY_TASK_MAX", "9"),
        ]);
        assert_eq!(
            resolve(None, None, &e).unwrap().0,
            Shard { index: 0, count: 5 }
        );
        // A strided array (--array=0-6:2): ids 0,2,4,6, count 4, id 6 is not a dense index.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "6"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        let err = resolve(None, None, &e).unwrap_err().to_string();
        assert!(
            err.contains("SLURM_ARRAY_TASK_ID") && err.contains("--shards"),
            "{err}"
        );
        // With --shards the id is the index: re-submitting only task 1 of 4.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
        ]);
        assert_eq!(
            resolve(None, Some(4), &e).unwrap().0,
            Shard { index: 1, count: 4 }
        );
        assert!(resolve(None, Some(1), &e).is_err());
    }

    #[test]
    fn slurm_comes_before_kubernetes_and_kubernetes_needs_shards() {
        let both = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("JOB_COMPLETION_INDEX", "0"),
        ]);
        assert_eq!(resolve(None, None, &both).unwrap().1, ShardSource::Slurm);
        let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert_eq!(
            resolve(None, Some(8), &k8s).unwrap(),
            (Shard { index: 3, count: 8 }, ShardSource::Kubernetes)
        );
        let err = resolve(None, None, &k8s).unwrap_err().to_string();
        assert!(
            err.contains("JOB_COMPLETION_INDEX") && err.contains("--shards"),
            "{err}"
        );
        assert!(resolve(None, Some(3), &k8s).is_err());
    }

    #[test]
    fn no_shard_and_no_scheduler_renders_everything() {
        let none = env(&[("SLURM_ARRAY_TASK_ID", " ")]);
        assert_eq!(
            resolve(None, None, &none).unwrap(),
            (Shard::WHOLE, ShardSource::Whole)
        );
        let err = resolve(None, Some(4), &none).unwrap_err().to_string();
        assert!(err.contains("--shard I/4"), "{err}");
    }

    #[test]
    fn malformed_environment_values_name_the_variable() {
        for (var, value) in [
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "-2"),
            ("SLURM_ARRAY_TASK_MIN", "1.5"),
        ] {
            let mut vars = vec![
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ];
            vars.retain(|(k, _)| *k != var);
            vars.push((var, value));
            let err = resolve(None, None, env(&vars)).unwrap_err().to_string();
            assert!(err.contains(var) && err.contains(value), "{err}");
        }
        let err = resolve(None, None, env(&[("SLURM_ARRAY_TASK_ID", "3")]))
            .unwrap_err()
            .to_string();
        assert!(err.contains("SLURM_ARRAY_TASK_COUNT"), "{err}");
        let err = resolve(None, Some(2), env(&[("JOB_COMPLETION_INDEX", "zero")]))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("JOB_COMPLETION_INDEX") && err.contains("zero"),
            "{err}"
        );
    }
}
