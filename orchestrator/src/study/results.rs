//! `study.json`, the results of one run of a study (or of one shard), and the merge of shards
//! into the results of the whole study.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::judge;
use super::outcome::Outcome;
use super::points::expand;
use super::shard::Shard;
use super::spec::Spec;
use super::StudyError;

/// Wall times of one execution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Runs at once.
    pub jobs: usize,
    /// Points run now (not kept from before).
    pub points_run: usize,
    /// Wall time of the execution [s].
    pub wall_s: f64,
    /// Sum of the wall times of the runs made now [s].
    pub runs_wall_s: f64,
}

/// `study.json`: the study's identity and text, its shard, timing and every record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResults {
    /// The study's name.
    pub name: String,
    /// CRC-32 of rubsim's version, the study file and its base scenarios.
    pub fingerprint: String,
    /// The study file's text.
    pub spec_text: String,
    /// CRC-32 of `spec_text` as written: a text edited afterwards, in one shard or in all of them
    /// alike, no longer matches it (the fingerprint cannot be recomputed from the text alone,
    /// since it covers the scenario files too). None in a study.json of an earlier rubsim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text_crc: Option<String>,
    /// Points in the whole study.
    pub points: usize,
    /// The slice this run covered (none: all of it).
    pub shard: Option<Shard>,
    /// Wall times of this run (none for a merge).
    pub timing: Option<Timing>,
    /// The recorded points, in point order.
    pub records: Vec<Outcome>,
    /// The rows an optimiser drew, one value per optimised entry (docs/studies.md "[optimise]").
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub drawn: Vec<Vec<f64>>,
}

impl StudyResults {
    /// Reads `DIR/study.json`.
    pub fn read(dir: &Path) -> Result<Self, StudyError> {
        let path = dir.join("study.json");
        let io = |message: String| StudyError::Io { path: path.display().to_string(), message };
        let text = plant::files::read_regular(&path).map_err(|e| io(e.to_string()))?;
        let results: Self = serde_json::from_str(&text).map_err(|e| io(format!("not a rubsim study.json: {e}")))?;
        match &results.text_crc {
            Some(crc) if *crc != text_crc(&results.spec_text) => Err(io(format!(
                "its study text was edited after the run (CRC-32 {} where it was written with {crc})",
                text_crc(&results.spec_text)
            ))),
            _ => Ok(results),
        }
    }

    /// The study file of these results, checked as a loaded one is (its structure, criteria,
    /// objectives and figures): a study.json is input, not trusted.
    pub fn spec(&self) -> Result<Spec, StudyError> {
        let mut spec: Spec = toml::from_str(&self.spec_text).map_err(|e| StudyError::Spec {
            path: "study.json".into(),
            key: "spec_text".into(),
            message: e.message().to_string(),
        })?;
        spec.drawn = self.drawn.clone();
        expand(&spec)?;
        judge::check(&spec)?;
        Ok(spec)
    }
}

/// A shard's records are its own: each point it owns once, each in `points/NNNN` of its index.
fn check_records(dir: &Path, r: &StudyResults) -> Result<(), StudyError> {
    let shard = r.shard.unwrap_or(Shard { index: 0, count: 1 });
    let owned = (0..r.points).filter(|&p| shard.owns(p)).count();
    let mut seen = vec![false; r.points];
    for record in &r.records {
        let expected = PathBuf::from("points").join(format!("{:04}", record.index));
        if record.index >= r.points || !shard.owns(record.index) || record.dir != expected {
            return Err(StudyError::Merge(format!(
                "{}: a record of point {} in `{}` is not shard {shard}'s (its points are p mod {} = {}, each in \
                 points/NNNN)",
                dir.display(),
                record.index,
                record.dir.display(),
                shard.count,
                shard.index
            )));
        }
        if std::mem::replace(&mut seen[record.index], true) {
            return Err(StudyError::Merge(format!("{}: point {} is recorded twice", dir.display(), record.index)));
        }
    }
    if r.records.len() != owned {
        return Err(StudyError::Merge(format!(
            "{}: shard {shard} has recorded {} of its {owned} points; run it to the end first (`rubsim study \
             SPEC --out {} --shard {shard}`)",
            dir.display(),
            r.records.len(),
            dir.display()
        )));
    }
    Ok(())
}

/// The CRC-32 of a study text, as `study.json` keeps it (`text_crc`).
pub fn text_crc(text: &str) -> String {
    format!("{:08x}", crc32fast::hash(text.as_bytes()))
}

/// Joins the shards' results into the study's: refuses shards of different studies or study
/// texts, of different shard counts, a shard twice or one missing, a shard that has not recorded
/// every point it owns, and a record outside its shard's `points/`. Each record's directory is
/// prefixed with the directory of its shard, where its run stays.
pub fn merge(dirs: &[PathBuf]) -> Result<StudyResults, StudyError> {
    let mut parts = Vec::new();
    for dir in dirs {
        let mut r = StudyResults::read(dir)?;
        check_records(dir, &r)?;
        for record in &mut r.records {
            record.dir = dir.join(&record.dir);
        }
        parts.push((dir, r));
    }
    let Some((first_dir, first)) = parts.first() else {
        return Err(StudyError::Merge("give the shards' directories".into()));
    };
    // The first shard's text is the study's, checked as a loaded study is.
    first.spec()?;
    let count = first.shard.map_or(1, |s| s.count);
    let mut seen = vec![None; count];
    for (dir, r) in &parts {
        if r.fingerprint != first.fingerprint {
            return Err(StudyError::Merge(format!(
                "{} is of another study (fingerprint {}, `{}`) than {} ({}, `{}`)",
                dir.display(),
                r.fingerprint,
                r.name,
                first_dir.display(),
                first.fingerprint,
                first.name
            )));
        }
        let shard = r.shard.unwrap_or(Shard { index: 0, count: 1 });
        if shard.count != count {
            return Err(StudyError::Merge(format!(
                "{} is shard {shard} of a split into {}, not {count}",
                dir.display(),
                shard.count
            )));
        }
        if let Some(other) = seen[shard.index].replace(dir) {
            return Err(StudyError::Merge(format!("{} and {} are both shard {shard}", other.display(), dir.display())));
        }
    }
    // The same study, so the same text: an edit leaves the fingerprint as it was.
    if let Some((dir, _)) = parts.iter().find(|(_, r)| r.spec_text != first.spec_text) {
        return Err(StudyError::Merge(format!(
            "{}: its study.json holds another study text than {}'s (same fingerprint, edited text)",
            dir.display(),
            first_dir.display()
        )));
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(StudyError::Merge(format!("shard {missing}/{count} is missing")));
    }
    let mut records: Vec<Outcome> = parts.iter().flat_map(|(_, r)| r.records.iter().cloned()).collect();
    records.sort_by_key(|r| r.index);
    Ok(StudyResults {
        name: first.name.clone(),
        fingerprint: first.fingerprint.clone(),
        spec_text: first.spec_text.clone(),
        text_crc: Some(text_crc(&first.spec_text)),
        points: first.points,
        shard: None,
        timing: None,
        records,
        drawn: first.drawn.clone(),
    })
}
