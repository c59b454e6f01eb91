//! The replay of a finished episode over HTTP: [`ReplayInfo`] (what the episode was, how many
//! frames it stored, its marks), [`Mark`] (a skill switch or an event to jump to),
//! [`ReplaySeries`] (the plotted values over the whole episode) and the query types of the
//! frame chunks and the series, with their limits.

use super::controller::Controller;
use super::frame::Frame;
use super::http::Mode;
use pirate_sim::env::EndReason;
use serde::{Deserialize, Serialize};

/// Most frames one `GET /api/replays/{id}/frames` answer holds.
pub const MAX_REPLAY_CHUNK: u64 = 1000;

/// Frames of a chunk when the query gives no `count`.
pub const DEFAULT_REPLAY_CHUNK: u64 = 200;

/// Most rows `GET /api/replays/{id}/series` answers with.
pub const MAX_SERIES_POINTS: u64 = 8000;

/// Rows of the series when the query gives no `points`.
pub const DEFAULT_SERIES_POINTS: u64 = 2000;

/// Longest replay id accepted (characters).
pub const MAX_REPLAY_ID_CHARS: usize = 80;

/// Whether `id` can name a replay: 1 to [`MAX_REPLAY_ID_CHARS`] lowercase ASCII letters,
/// digits or `-` (replay ids are `SESSION-eN`), so it never names a path outside the replays
/// directory.
pub fn valid_replay_id(id: &str) -> bool {
    (1..=MAX_REPLAY_ID_CHARS).contains(&id.len())
        && id
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
}

/// What a [`Mark`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MarkKind {
    /// The hierarchical controller switched to the skill `text` names.
    Skill,
    /// Something else happened (the episode ended, the simulation was paused…).
    Event,
}

/// A moment of an episode the replay's timeline can jump to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mark {
    /// Index of the first stored frame that shows it (0-based).
    pub frame: u64,
    /// Simulated time of that frame (s).
    pub sim_time_s: f32,
    /// A skill switch or another event.
    pub kind: MarkKind,
    /// The skill's name, or what happened.
    pub text: String,
}

/// `GET /api/replays/{id}`: a finished episode whose frames can be replayed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplayInfo {
    /// The replay's id: `SESSION-eN`, the session's N-th episode.
    pub id: String,
    /// The session the episode ran in.
    pub session_id: String,
    /// The episode's number in its session (1 for the first).
    pub episode: u32,
    /// The scenario's name.
    pub scenario: String,
    /// The episode seed.
    pub seed: u64,
    /// Who drove.
    pub controller: Controller,
    /// `free` or `study`.
    pub mode: Mode,
    /// Who operated, if given.
    pub operator: Option<String>,
    /// The trial the episode was recorded as, `null` when it was not.
    pub trial_id: Option<i64>,
    /// Frames stored: every frame the session published in the episode, in order.
    pub frames: u64,
    /// Control steps taken.
    pub steps: u32,
    /// Simulated time at the end (s).
    pub sim_time_s: f32,
    /// Progress at the end: the front module's arclength (m).
    pub distance_m: f32,
    /// Why the episode ended.
    pub end_reason: EndReason,
    /// What went wrong, for `diverged` and `policy_error`.
    pub end_detail: Option<String>,
    /// Skill switches and events, in frame order.
    pub marks: Vec<Mark>,
    /// The URL of the episode's rerun recording.
    pub recording: String,
}

/// The query of `GET /api/replays/{id}/frames`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FramesQuery {
    /// Index of the first frame (0-based); 0 when absent.
    pub from: Option<u64>,
    /// How many frames, 1 to [`MAX_REPLAY_CHUNK`]; [`DEFAULT_REPLAY_CHUNK`] when absent.
    pub count: Option<u64>,
}

impl FramesQuery {
    /// The frames `from..to` this query selects of an episode of `frames` frames, or why it
    /// selects none (a `from` past the end, a `count` of 0 or above the limit).
    pub fn range(&self, frames: u64) -> Result<std::ops::Range<u64>, String> {
        let from = self.from.unwrap_or(0);
        let count = self.count.unwrap_or(DEFAULT_REPLAY_CHUNK);
        if !(1..=MAX_REPLAY_CHUNK).contains(&count) {
            return Err(format!("count {count} is outside [1, {MAX_REPLAY_CHUNK}]"));
        }
        if from >= frames {
            return Err(format!(
                "from {from} is past the last frame: the episode has {frames} frames (0 to {})",
                frames.saturating_sub(1)
            ));
        }
        Ok(from..(from + count).min(frames))
    }
}

/// The query of `GET /api/replays/{id}/series`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeriesQuery {
    /// Most rows, 2 to [`MAX_SERIES_POINTS`]; [`DEFAULT_SERIES_POINTS`] when absent.
    pub points: Option<u64>,
}

impl SeriesQuery {
    /// The number of rows asked for, or why it is refused.
    pub fn points(&self) -> Result<u64, String> {
        let points = self.points.unwrap_or(DEFAULT_SERIES_POINTS);
        if (2..=MAX_SERIES_POINTS).contains(&points) {
            Ok(points)
        } else {
            Err(format!(
                "points {points} is outside [2, {MAX_SERIES_POINTS}]"
            ))
        }
    }
}

/// The names of the plotted values, in the order a series row holds them.
pub const SERIES_COLUMNS: [&str; SERIES_WIDTH] = [
    "sim_time_s",
    "progress_m",
    "reward",
    "joint_1",
    "joint_2",
    "joint_3",
    "joint_4",
    "joint_5",
    "joint_6",
    "joint_speed_1",
    "joint_speed_2",
    "joint_speed_3",
    "joint_speed_4",
    "joint_speed_5",
    "joint_speed_6",
    "wheel_speed_1",
    "wheel_speed_2",
    "wheel_speed_3",
    "wheel_speed_4",
    "wheel_speed_5",
    "wheel_speed_6",
    "wheel_force_1",
    "wheel_force_2",
    "wheel_force_3",
    "wheel_force_4",
    "wheel_force_5",
    "wheel_force_6",
    "skill",
];

/// Values per series row.
pub const SERIES_WIDTH: usize = 28;

/// The skills in the order the series' `skill` column numbers them from 1 (0: none).
pub const SERIES_SKILLS: [&str; 3] = ["clamp-drive", "enter-turn", "exit-turn"];

/// One frame's plotted values, in [`SERIES_COLUMNS`] order.
pub fn series_row(f: &Frame) -> [f32; SERIES_WIDTH] {
    let mut row = [0.0; SERIES_WIDTH];
    row[0] = f.sim_time_s;
    row[1] = f.progress_m;
    row[2] = f.reward;
    row[3..9].copy_from_slice(&f.joints);
    row[9..15].copy_from_slice(&f.joint_speeds);
    row[15..21].copy_from_slice(&f.wheel_speeds);
    row[21..27].copy_from_slice(&f.wheel_forces_n);
    row[27] = f
        .skill
        .and_then(|s| SERIES_SKILLS.iter().position(|n| *n == s.name()))
        .map_or(0.0, |i| (i + 1) as f32);
    row
}

/// `GET /api/replays/{id}/series`: the plotted values over the whole episode, column by
/// column, at most `points` rows (every k-th stored frame, the last one always included).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplaySeries {
    /// The column names ([`SERIES_COLUMNS`]).
    pub columns: Vec<String>,
    /// The stored frame each row is taken from.
    pub frames: Vec<u64>,
    /// `values[c][r]`: column `c` of row `r`.
    pub values: Vec<Vec<f32>>,
    /// The skill names the `skill` column numbers from 1 (0: none).
    pub skills: Vec<String>,
}

impl ReplaySeries {
    /// The series of `rows` (each stored frame's values, in order) thinned to at most
    /// `points` rows.
    pub fn thinned(rows: &[[f32; SERIES_WIDTH]], points: u64) -> Self {
        let n = rows.len() as u64;
        let stride = n.div_ceil(points.max(2) - 1).max(1);
        let mut frames: Vec<u64> = (0..n).step_by(stride as usize).collect();
        if n > 0 && frames.last() != Some(&(n - 1)) {
            frames.push(n - 1);
        }
        let values = (0..SERIES_WIDTH)
            .map(|c| frames.iter().map(|&i| rows[i as usize][c]).collect())
            .collect();
        Self {
            columns: SERIES_COLUMNS.iter().map(|c| c.to_string()).collect(),
            frames,
            values,
            skills: SERIES_SKILLS.iter().map(|s| s.to_string()).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_ids_name_a_replay() {
        assert!(valid_replay_id("s3-0a1b2c3d-e1"));
        for bad in [
            "",
            "../study",
            "s3/e1",
            "S3-E1",
            "s3-e1.rrd",
            &"a".repeat(81),
        ] {
            assert!(!valid_replay_id(bad), "{bad}");
        }
    }

    #[test]
    fn frame_ranges_stay_inside_the_episode_and_the_limit() {
        let q = |from, count| FramesQuery { from, count };
        assert_eq!(q(None, None).range(50), Ok(0..50));
        assert_eq!(q(Some(10), Some(5)).range(50), Ok(10..15));
        assert_eq!(q(Some(48), Some(5)).range(50), Ok(48..50));
        assert!(q(Some(50), None).range(50).unwrap_err().contains("past"));
        assert!(q(None, Some(0)).range(50).is_err());
        assert!(q(None, Some(MAX_REPLAY_CHUNK + 1)).range(50).is_err());
        assert!(q(None, None).range(0).is_err());
    }

    #[test]
    fn a_thinned_series_keeps_the_first_and_last_rows_within_the_limit() {
        let rows: Vec<[f32; SERIES_WIDTH]> = (0..1001)
            .map(|i| {
                let mut r = [0.0; SERIES_WIDTH];
                r[0] = i as f32;
                r
            })
            .collect();
        let s = ReplaySeries::thinned(&rows, 100);
        assert!(s.frames.len() <= 101, "{}", s.frames.len());
        assert_eq!(s.frames[0], 0);
        assert_eq!(*s.frames.last().unwrap(), 1000);
        assert_eq!(s.values[0].len(), s.frames.len());
        assert_eq!(s.values[0][1], s.frames[1] as f32);
        let all = ReplaySeries::thinned(&rows[..10], 100);
        assert_eq!(all.frames, (0..10).collect::<Vec<_>>());
        assert_eq!(SERIES_COLUMNS.len(), SERIES_WIDTH);
    }
}
