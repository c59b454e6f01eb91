//! [`ReplayStore`]: reads the finished episodes' replays from the recordings directory: their
//! info, chunks of frames by index (found through the offsets file, so a chunk of a long
//! episode costs what the chunk costs), the plotted series thinned to a number of rows, and
//! the recording file.

use super::files;
use crate::protocol::replay::{
    valid_replay_id, FramesQuery, ReplayInfo, ReplaySeries, SeriesQuery, SERIES_WIDTH,
};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Why a replay cannot be served.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ReplayError {
    /// No finished replay has this id (or the id cannot name one).
    #[error("{0}")]
    NotFound(String),
    /// The query asks for frames or rows the replay cannot give.
    #[error("{0}")]
    BadQuery(String),
    /// A replay file could not be read.
    #[error("{0}")]
    Io(String),
}

/// The replays under one recordings directory.
#[derive(Clone, Debug)]
pub struct ReplayStore {
    dir: PathBuf,
}

/// `e` as a read error of `path`.
fn io(path: &Path) -> impl Fn(std::io::Error) -> ReplayError + '_ {
    move |e| ReplayError::Io(format!("cannot read {}: {e}", path.display()))
}

impl ReplayStore {
    /// The replays in `dir` (the server's recordings directory).
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
        }
    }

    /// The directory of replay `id` (which must be a valid id).
    pub fn episode_dir(&self, id: &str) -> PathBuf {
        self.dir.join(id)
    }

    /// The directory of the finished replay `id`, or `not_found`.
    fn finished(&self, id: &str) -> Result<PathBuf, ReplayError> {
        let missing = || ReplayError::NotFound(format!("replay `{id}` does not exist"));
        if !valid_replay_id(id) {
            return Err(missing());
        }
        let dir = self.episode_dir(id);
        if dir.join(files::META).is_file() {
            Ok(dir)
        } else {
            Err(missing())
        }
    }

    /// The info of the finished replay `id`.
    pub fn info(&self, id: &str) -> Result<ReplayInfo, ReplayError> {
        let path = self.finished(id)?.join(files::META);
        let text = std::fs::read_to_string(&path).map_err(io(&path))?;
        serde_json::from_str(&text)
            .map_err(|e| ReplayError::Io(format!("{} is not a replay's info: {e}", path.display())))
    }

    /// The scene message of the finished replay `id`, as JSON text.
    pub fn scene(&self, id: &str) -> Result<String, ReplayError> {
        let path = self.finished(id)?.join(files::SCENE);
        std::fs::read_to_string(&path).map_err(io(&path))
    }

    /// The frames `query` selects of replay `id`: their JSON messages, one a line, as the
    /// live WebSocket sent them.
    pub fn frames(&self, id: &str, query: &FramesQuery) -> Result<Vec<u8>, ReplayError> {
        let info = self.info(id)?;
        let range = query.range(info.frames).map_err(ReplayError::BadQuery)?;
        let dir = self.episode_dir(id);
        let index_path = dir.join(files::INDEX);
        let frames_path = dir.join(files::FRAMES);
        let mut index = File::open(&index_path).map_err(io(&index_path))?;
        let mut frames = File::open(&frames_path).map_err(io(&frames_path))?;
        let end_of_file = frames.metadata().map_err(io(&frames_path))?.len();
        let offset = |index: &mut File, i: u64| -> Result<u64, ReplayError> {
            if i >= info.frames {
                return Ok(end_of_file);
            }
            let mut b = [0u8; 8];
            index
                .seek(SeekFrom::Start(i * 8))
                .map_err(io(&index_path))?;
            index.read_exact(&mut b).map_err(io(&index_path))?;
            Ok(u64::from_le_bytes(b))
        };
        let start = offset(&mut index, range.start)?;
        let end = offset(&mut index, range.end)?;
        if end < start || end > end_of_file {
            return Err(ReplayError::Io(format!(
                "{} does not match its offsets",
                frames_path.display()
            )));
        }
        let mut bytes = vec![0u8; (end - start) as usize];
        frames
            .seek(SeekFrom::Start(start))
            .map_err(io(&frames_path))?;
        frames.read_exact(&mut bytes).map_err(io(&frames_path))?;
        Ok(bytes)
    }

    /// The plotted values of replay `id` over the whole episode, thinned to the rows `query`
    /// asks for.
    pub fn series(&self, id: &str, query: &SeriesQuery) -> Result<ReplaySeries, ReplayError> {
        let points = query.points().map_err(ReplayError::BadQuery)?;
        let info = self.info(id)?;
        let path = self.episode_dir(id).join(files::SERIES);
        let bytes = std::fs::read(&path).map_err(io(&path))?;
        let row_bytes = SERIES_WIDTH * 4;
        let rows: Vec<[f32; SERIES_WIDTH]> = bytes
            .chunks_exact(row_bytes)
            .take(info.frames as usize)
            .map(|chunk| {
                let mut row = [0.0; SERIES_WIDTH];
                for (v, b) in row.iter_mut().zip(chunk.chunks_exact(4)) {
                    *v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                }
                row
            })
            .collect();
        Ok(ReplaySeries::thinned(&rows, points))
    }

    /// The rerun recording file of the finished replay `id`.
    pub fn recording(&self, id: &str) -> Result<PathBuf, ReplayError> {
        let path = self.finished(id)?.join(files::RECORDING);
        if path.is_file() {
            Ok(path)
        } else {
            Err(ReplayError::NotFound(format!(
                "replay `{id}` has no recording"
            )))
        }
    }

    /// Removes the oldest finished replays (by when their info was written) beyond the newest
    /// `keep`, with their recordings; a replay still being written is never touched. Returns
    /// the ids removed.
    pub fn prune(&self, keep: usize) -> Vec<String> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        let mut finished: Vec<(std::time::SystemTime, String)> = entries
            .filter_map(Result::ok)
            .filter_map(|e| {
                let id = e.file_name().to_str()?.to_string();
                let written = std::fs::metadata(e.path().join(files::META))
                    .and_then(|m| m.modified())
                    .ok()?;
                valid_replay_id(&id).then_some((written, id))
            })
            .collect();
        finished.sort();
        let excess = finished.len().saturating_sub(keep);
        finished
            .into_iter()
            .take(excess)
            .filter_map(
                |(_, id)| match std::fs::remove_dir_all(self.episode_dir(&id)) {
                    Ok(()) => Some(id),
                    Err(e) => {
                        tracing::warn!(replay = %id, "cannot remove the old replay: {e}");
                        None
                    }
                },
            )
            .collect()
    }

    /// The recording file of session `session`'s latest episode that has one (the running
    /// episode's, as far as it is written), or the whole-session `SESSION.rrd` an earlier
    /// version of the server wrote.
    pub fn session_recording(&self, session: &str) -> Option<PathBuf> {
        if !valid_replay_id(session) {
            return None;
        }
        let latest = (1..)
            .map(|n| {
                self.episode_dir(&super::replay_id(session, n))
                    .join(files::RECORDING)
            })
            .take_while(|p| p.is_file())
            .last();
        latest.or_else(|| Some(self.dir.join(format!("{session}.rrd"))).filter(|p| p.is_file()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, SystemTime};

    #[test]
    fn pruning_keeps_the_newest_finished_replays_and_every_unfinished_one() {
        let dir = std::env::temp_dir().join(format!("pirate-prune-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let store = ReplayStore::new(&dir);
        let t0 = SystemTime::now() - Duration::from_secs(100);
        for (i, id) in ["s2-b-e1", "s1-a-e1", "s1-a-e2"].iter().enumerate() {
            let d = store.episode_dir(id);
            std::fs::create_dir_all(&d).unwrap();
            let meta = std::fs::File::create(d.join(files::META)).unwrap();
            meta.set_modified(t0 + Duration::from_secs(10 * i as u64))
                .unwrap();
        }
        std::fs::create_dir_all(store.episode_dir("s3-c-e1")).unwrap();
        assert_eq!(store.prune(2), vec!["s2-b-e1".to_string()]);
        assert!(
            store.episode_dir("s3-c-e1").is_dir(),
            "the running episode stays"
        );
        assert!(store.episode_dir("s1-a-e2").is_dir());
        assert!(store.prune(2).is_empty());
        assert_eq!(store.prune(0).len(), 2);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
