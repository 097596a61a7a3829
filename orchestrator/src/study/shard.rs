//! A shard of a study: the I-th of N slices of its points, as `--shard`, a Slurm job array or a
//! Kubernetes indexed Job gives it.

use serde::{Deserialize, Serialize};

/// The I-th of N slices of a study: the points p with p mod N = I.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "ShardFile")]
pub struct Shard {
    /// I, from 0.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// `I/N` with 0 ≤ I < N.
    pub fn parse(text: &str) -> Result<Self, String> {
        let rule = || format!("--shard {text}: give I/N, the I-th of N slices, 0 ≤ I < N");
        let (i, n) = text.split_once('/').ok_or_else(rule)?;
        let (index, count) = (i.trim().parse().map_err(|_| rule())?, n.trim().parse().map_err(|_| rule())?);
        Self::new(index, count).ok_or_else(rule)
    }

    /// I/N, if 0 ≤ I < N.
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (count >= 1 && index < count).then_some(Self { index, count })
    }

    /// The shard an array job gives: Slurm's `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` (0 if
    /// unset) of `SLURM_ARRAY_TASK_COUNT`, or Kubernetes' `JOB_COMPLETION_INDEX` of `count`
    /// (an indexed Job's `completions`). None outside an array job.
    pub fn from_env(get: impl Fn(&str) -> Option<String>, count: Option<usize>) -> Result<Option<Self>, String> {
        let number = |name: &str| -> Result<Option<usize>, String> {
            get(name)
                .map(|v| v.trim().parse().map_err(|_| format!("{name} = {v:?}: must be a whole number ≥ 0")))
                .transpose()
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let total = number("SLURM_ARRAY_TASK_COUNT")?
                .ok_or("SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_COUNT: run the study as a job array")?;
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id
                .checked_sub(min)
                .ok_or(format!("SLURM_ARRAY_TASK_ID = {id} is below SLURM_ARRAY_TASK_MIN = {min}"))?;
            return Self::new(index, total)
                .map(Some)
                .ok_or(format!("SLURM_ARRAY_TASK_ID − MIN = {index} of SLURM_ARRAY_TASK_COUNT = {total}: the array must be contiguous (--array=0-{})", total.max(1) - 1));
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = count.ok_or("JOB_COMPLETION_INDEX is set: give --shards N, the indexed Job's completions")?;
            return Self::new(index, count)
                .map(Some)
                .ok_or(format!("JOB_COMPLETION_INDEX = {index}: must be below --shards {count}"));
        }
        match count {
            Some(n) => {
                Err(format!("--shards {n}: JOB_COMPLETION_INDEX is not set (outside an indexed Job, give --shard I/N)"))
            }
            None => Ok(None),
        }
    }

    /// Whether point `p` is this shard's.
    pub fn owns(&self, p: usize) -> bool {
        p % self.count == self.index
    }
}

/// A shard as a file writes it, checked on reading: a study.json whose shard index is not below
/// its count is refused, not trusted.
#[derive(Deserialize)]
struct ShardFile {
    index: usize,
    count: usize,
}

impl TryFrom<ShardFile> for Shard {
    type Error = String;

    fn try_from(s: ShardFile) -> Result<Self, String> {
        Shard::new(s.index, s.count).ok_or(format!("shard {}/{}: the index must be below the count", s.index, s.count))
    }
}
