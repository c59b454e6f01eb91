//! The learning curve of a run, `curve.csv`: one row per update, appended as the run goes,
//! trimmed back to the checkpoint on resume, and read by the plotter and `policies/results.sh`.
//! Numbers are written as Rust prints them (`wall_s` to 0.1 s, a non-finite value as an empty
//! field), so the curves committed under `docs/results/curves/` keep their bytes.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::error::{Fallible, FileOp, LearnError};
use super::ppo::UpdateStats;
#[cfg(doc)]
use pirate_sim::env::RewardTerms;

/// File of the learning curve in a run directory.
pub const CURVE_FILE: &str = "curve.csv";

/// Columns of `curve.csv`, in order: the update's stats, then the recent episodes' mean
/// reward by term (`reward_` and a [`RewardTerms::NAMES`] entry; absent in older curves), then
/// the success rate of the recent climb alignments (absent in older curves).
pub const CURVE_COLUMNS: [&str; 20] = [
    "update",
    "steps",
    "wall_s",
    "episodes",
    "mean_reward",
    "mean_distance_m",
    "success_rate",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_frac",
    "steps_per_s",
    "reward_progress",
    "reward_clamping",
    "reward_camera",
    "reward_shaping",
    "reward_bonus",
    "reward_penalty",
    "climb_success_rate",
];

/// One row of `curve.csv`: an update's stats and the wall time when it finished; a value that
/// was not finite (no episode had ended yet) is `None`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct CurveRow {
    /// Updates done so far.
    pub update: u64,
    /// Environment steps so far.
    pub steps: u64,
    /// Wall time over all sessions of the run (s).
    pub wall_s: f64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Mean reward of the recent episodes.
    pub mean_reward: Option<f32>,
    /// Their mean final distance (m).
    pub mean_distance_m: Option<f32>,
    /// Their success rate.
    pub success_rate: Option<f32>,
    /// Clipped surrogate loss.
    pub policy_loss: Option<f32>,
    /// Value loss.
    pub value_loss: Option<f32>,
    /// Entropy.
    pub entropy: Option<f32>,
    /// Approximate KL between the old and the new policy.
    pub approx_kl: Option<f32>,
    /// Fraction of clipped samples.
    pub clip_frac: Option<f32>,
    /// Environment steps per second of the update.
    pub steps_per_s: Option<f32>,
    /// Mean progress term of the recent episodes' rewards.
    #[serde(default)]
    pub reward_progress: Option<f32>,
    /// Mean clamping term.
    #[serde(default)]
    pub reward_clamping: Option<f32>,
    /// Mean camera-alignment term.
    #[serde(default)]
    pub reward_camera: Option<f32>,
    /// Mean shaping term.
    #[serde(default)]
    pub reward_shaping: Option<f32>,
    /// Mean goal bonus.
    #[serde(default)]
    pub reward_bonus: Option<f32>,
    /// Mean failure penalty.
    #[serde(default)]
    pub reward_penalty: Option<f32>,
    /// Success rate of the recent stretches lining the robot up for a climbing bend (none
    /// in a run without them).
    #[serde(default)]
    pub climb_success_rate: Option<f32>,
}

impl CurveRow {
    /// The row of update `s`, finished at `wall_s`.
    pub fn new(s: &UpdateStats, wall_s: f64) -> Self {
        let finite = |v: f32| v.is_finite().then_some(v);
        Self {
            update: s.update,
            steps: s.steps,
            wall_s,
            episodes: s.episodes,
            mean_reward: finite(s.mean_reward),
            mean_distance_m: finite(s.mean_distance_m),
            success_rate: finite(s.success_rate),
            policy_loss: finite(s.policy_loss),
            value_loss: finite(s.value_loss),
            entropy: finite(s.entropy),
            approx_kl: finite(s.approx_kl),
            clip_frac: finite(s.clip_frac),
            steps_per_s: finite(s.steps_per_s),
            reward_progress: finite(s.mean_terms[0]),
            reward_clamping: finite(s.mean_terms[1]),
            reward_camera: finite(s.mean_terms[2]),
            reward_shaping: finite(s.mean_terms[3]),
            reward_bonus: finite(s.mean_terms[4]),
            reward_penalty: finite(s.mean_terms[5]),
            climb_success_rate: finite(s.climb_success_rate),
        }
    }

    /// The row's fields as they are written (serde's CSV writer would print floats otherwise).
    fn record(&self) -> [String; 20] {
        let v = |v: Option<f32>| v.map(|v| v.to_string()).unwrap_or_default();
        [
            self.update.to_string(),
            self.steps.to_string(),
            format!("{:.1}", self.wall_s),
            self.episodes.to_string(),
            v(self.mean_reward),
            v(self.mean_distance_m),
            v(self.success_rate),
            v(self.policy_loss),
            v(self.value_loss),
            v(self.entropy),
            v(self.approx_kl),
            v(self.clip_frac),
            v(self.steps_per_s),
            v(self.reward_progress),
            v(self.reward_clamping),
            v(self.reward_camera),
            v(self.reward_shaping),
            v(self.reward_bonus),
            v(self.reward_penalty),
            v(self.climb_success_rate),
        ]
    }
}

/// A `curve.csv` open for appending rows; each row is flushed as it is written, so the curve
/// is whole up to the last update when a run is stopped.
pub struct CurveWriter {
    path: PathBuf,
    csv: csv::Writer<File>,
}

impl CurveWriter {
    /// Opens the curve at `path` (its header already written, see [`trim`]) to append to.
    pub fn append(path: &Path) -> Fallible<Self> {
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(LearnError::io(FileOp::Append, path))?;
        Ok(Self {
            path: path.to_path_buf(),
            csv: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(file),
        })
    }

    /// Appends `row`.
    pub fn push(&mut self, row: &CurveRow) -> Fallible<()> {
        self.csv
            .write_record(row.record())
            .map_err(csv_error(&self.path))?;
        self.csv
            .flush()
            .map_err(LearnError::io(FileOp::Append, &self.path))
    }
}

/// A reader of the curve at `path`, its first line taken as the header.
fn reader(path: &Path) -> Fallible<csv::Reader<File>> {
    let file = File::open(path).map_err(LearnError::io(FileOp::Read, path))?;
    Ok(csv::Reader::from_reader(file))
}

/// A CSV error of the curve at `path`.
fn csv_error(path: &Path) -> impl Fn(csv::Error) -> LearnError + '_ {
    move |source| LearnError::Csv {
        path: path.to_path_buf(),
        source,
    }
}

/// Rewrites the curve at `path` with the header and the rows of updates up to `updates`, as
/// they were (rows written after the last checkpoint are dropped on resume, since those
/// updates are redone); a missing curve becomes the header alone.
pub fn trim(path: &Path, updates: u64) -> Fallible<()> {
    let kept = if path.exists() {
        let mut rows = Vec::new();
        for record in reader(path)?.into_records() {
            let record = record.map_err(csv_error(path))?;
            let update = record.get(0).and_then(|u| u.parse::<u64>().ok());
            if update.is_some_and(|u| u <= updates) {
                rows.push(record);
            }
        }
        // A curve from before the later columns gets them empty.
        for row in &mut rows {
            let missing = CURVE_COLUMNS.len().saturating_sub(row.len());
            row.extend(std::iter::repeat_n("", missing));
        }
        rows
    } else {
        Vec::new()
    };
    let file = File::create(path).map_err(LearnError::io(FileOp::Write, path))?;
    let mut out = csv::Writer::from_writer(file);
    out.write_record(CURVE_COLUMNS).map_err(csv_error(path))?;
    for record in &kept {
        out.write_record(record).map_err(csv_error(path))?;
    }
    out.flush().map_err(LearnError::io(FileOp::Write, path))
}

/// Every row of the curve at `path`.
pub fn read(path: &Path) -> Fallible<Vec<CurveRow>> {
    reader(path)?
        .deserialize()
        .collect::<Result<_, _>>()
        .map_err(csv_error(path))
}

/// One column of the curve at `path` against steps: `(steps, value)` for each row where the
/// column has a value.
pub fn read_column(path: &Path, column: &str) -> Fallible<Vec<(f64, f64)>> {
    let mut csv = reader(path)?;
    let header = csv.headers().map_err(csv_error(path))?.clone();
    let find = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| LearnError::NoColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
            })
    };
    let (xs, ys) = (find("steps")?, find(column)?);
    let mut points = Vec::new();
    for record in csv.records() {
        let record = record.map_err(csv_error(path))?;
        let number = |k: usize| record.get(k).and_then(|v| v.parse::<f64>().ok());
        if let (Some(x), Some(y)) = (number(xs), number(ys)) {
            points.push((x, y));
        }
    }
    Ok(points)
}

/// Writes `rows` as a whole curve to `path`, header first.
#[cfg(test)]
fn write(path: &Path, rows: &[CurveRow]) -> Fallible<()> {
    crate::error::write_file(path, CURVE_COLUMNS.join(",") + "\n")?;
    let mut w = CurveWriter::append(path)?;
    rows.iter().try_for_each(|r| w.push(r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_policies::onnx::testing::TempDir;

    /// A curve committed by `policies/results.sh` before the reward terms were logged, with
    /// empty fields before the first episode.
    fn committed() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../docs/results/curves/srl-kinematic-seed-1.csv")
    }

    #[test]
    fn every_committed_curve_reads_back_and_writes_the_same_bytes() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results/curves");
        let dir_entries = std::fs::read_dir(&dir).unwrap();
        let tmp = TempDir::new("curve-bytes");
        let mut checked = 0;
        for entry in dir_entries {
            let path = entry.unwrap().path();
            let rows = read(&path).unwrap();
            assert!(
                !rows.is_empty() && rows[0].update == 1,
                "{}",
                path.display()
            );
            let copy = tmp.path().join(CURVE_FILE);
            write(&copy, &rows).unwrap();
            assert_eq!(read(&copy).unwrap(), rows, "{}", path.display());
            // A curve in today's layout is written back byte for byte.
            let text = std::fs::read_to_string(&path).unwrap();
            let current = std::fs::read_to_string(&copy).unwrap();
            if text.starts_with(&(CURVE_COLUMNS.join(",") + "\n")) {
                assert_eq!(current, text, "{}", path.display());
            }
            let again = tmp.path().join("again.csv");
            write(&again, &read(&copy).unwrap()).unwrap();
            assert_eq!(std::fs::read_to_string(&again).unwrap(), current);
            checked += 1;
        }
        assert!(checked > 0);
        assert!(read(&committed())
            .unwrap()
            .iter()
            .any(|r| r.mean_reward.is_none()));
    }

    #[test]
    fn trimming_keeps_the_rows_up_to_the_checkpoint_verbatim() {
        let dir = TempDir::new("curve-trim");
        // A curve from before the reward terms keeps its rows, the terms left empty.
        let old = dir.path().join("old.csv");
        std::fs::copy(committed(), &old).unwrap();
        trim(&old, u64::MAX).unwrap();
        assert_eq!(read(&old).unwrap(), read(&committed()).unwrap());
        let text = std::fs::read_to_string(&old).unwrap();
        let copy = dir.path().join(CURVE_FILE);
        std::fs::write(&copy, &text).unwrap();
        trim(&copy, u64::MAX).unwrap();
        assert_eq!(std::fs::read_to_string(&copy).unwrap(), text);
        trim(&copy, 2).unwrap();
        let first: Vec<&str> = text.lines().take(3).collect();
        assert_eq!(
            std::fs::read_to_string(&copy).unwrap(),
            first.join("\n") + "\n"
        );
        // A curve from before the climb column keeps its rows, the column left empty.
        let terms = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../docs/results/curves/hrl-visual-enter-turn-climb-roll-seed-5.csv");
        let before = dir.path().join("terms.csv");
        std::fs::copy(&terms, &before).unwrap();
        trim(&before, u64::MAX).unwrap();
        let rows = read(&before).unwrap();
        assert_eq!(rows, read(&terms).unwrap());
        assert!(rows.iter().all(|r| r.climb_success_rate.is_none()));
        let trimmed = std::fs::read_to_string(&before).unwrap();
        assert!(trimmed
            .lines()
            .all(|l| l.split(',').count() == CURVE_COLUMNS.len()));
        let fresh = dir.path().join("fresh.csv");
        trim(&fresh, 0).unwrap();
        assert_eq!(
            std::fs::read_to_string(&fresh).unwrap(),
            CURVE_COLUMNS.join(",") + "\n"
        );
    }

    #[test]
    fn a_column_is_read_against_steps_skipping_empty_values() {
        let steps = read_column(&committed(), "steps").unwrap();
        let reward = read_column(&committed(), "mean_reward").unwrap();
        assert_eq!(steps[0], (1000.0, 1000.0));
        assert!(!reward.is_empty() && reward.len() < steps.len());
        let e = read_column(&committed(), "reward").unwrap_err();
        assert!(e.to_string().ends_with("no column `reward`"), "{e}");
    }
}
