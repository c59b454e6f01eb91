//! [`EpisodeRecorder`]: what a recorded session writes about each episode while it runs, the
//! rerun recording and the replay, both streamed to the episode's directory; the session
//! thread owns it and tells it when an episode begins, what each published frame and mark is,
//! and whether the episode finished (its replay kept) or was dropped (reset midway).

use crate::protocol::replay::{MarkKind, ReplayInfo};
use crate::protocol::{Frame, Scene};
use crate::recording::Recorder;
use crate::replay::{files, replay_id, ReplayStore, ReplayWriter};
use std::path::PathBuf;

/// The recording of a session's episodes, one directory each under the recordings directory.
pub struct EpisodeRecorder {
    session: String,
    dir: PathBuf,
    rerun: Recorder,
    /// The running episode's replay and id, between `begin` and `finish` or `drop_episode`.
    replay: Option<(String, ReplayWriter)>,
    /// Episodes finished so far: the next one is number `finished + 1`.
    finished: u32,
    /// Finished replays kept in the directory (the oldest beyond are removed), all if `None`.
    keep: Option<usize>,
}

impl EpisodeRecorder {
    /// Records session `session`'s episodes into `dir`, streaming them to a live rerun
    /// viewer too when `rerun` has one; after each finished episode only the newest `keep`
    /// finished replays of `dir` are kept, when given.
    pub fn new(session: &str, dir: PathBuf, rerun: Recorder, keep: Option<usize>) -> Self {
        Self {
            session: session.to_string(),
            dir,
            rerun,
            replay: None,
            finished: 0,
            keep,
        }
    }

    /// The running episode's replay id, if it is recorded.
    pub fn current(&self) -> Option<&str> {
        self.replay.as_ref().map(|(id, _)| id.as_str())
    }

    /// Starts recording a new episode on `scene` (dropping an episode that did not finish).
    pub fn begin(&mut self, scene: &Scene, scene_json: &str) {
        self.drop_episode();
        let id = replay_id(&self.session, self.finished + 1);
        let dir = self.dir.join(&id);
        match ReplayWriter::create(&dir, scene_json) {
            Ok(w) => self.replay = Some((id.clone(), w)),
            Err(e) => {
                tracing::warn!(episode = %id, "no replay: cannot write {}: {e}", dir.display())
            }
        }
        if let Err(e) = self
            .rerun
            .begin_episode(&id, &dir.join(files::RECORDING), scene)
        {
            tracing::warn!(episode = %id, "not recorded: {e}");
        }
    }

    /// Records a published frame whose JSON message is `text`.
    pub fn frame(&mut self, text: &str, frame: &Frame) {
        self.rerun.frame(frame);
        if let Some((id, w)) = &mut self.replay {
            if let Err(e) = w.frame(text, frame) {
                tracing::warn!(episode = %id, "replay frame not written: {e}");
            }
        }
    }

    /// Records a mark (a skill switch or an event) at the next frame, at `sim_time_s`.
    pub fn mark(&mut self, kind: MarkKind, text: &str, sim_time_s: f32) {
        let rerun_text = match kind {
            MarkKind::Skill => format!("skill: {text}"),
            MarkKind::Event => text.to_string(),
        };
        self.rerun.event(&rerun_text);
        if let Some((id, w)) = &mut self.replay {
            if let Err(e) = w.mark(kind, text, sim_time_s) {
                tracing::warn!(episode = %id, "replay mark not written: {e}");
            }
        }
    }

    /// The episode finished: its recording file is completed and its replay's `info`
    /// written. Returns the replay's id when the replay was kept.
    pub fn finish(&mut self, info: impl FnOnce(&str) -> ReplayInfo) -> Option<String> {
        self.rerun.end_episode();
        self.finished += 1;
        let (id, w) = self.replay.take()?;
        match w.finish(info(&id)) {
            Ok(_) => {
                if let Some(keep) = self.keep {
                    for old in ReplayStore::new(&self.dir).prune(keep) {
                        tracing::info!(replay = %old, "old replay removed (--max-replays {keep})");
                    }
                }
                Some(id)
            }
            Err(e) => {
                tracing::warn!(episode = %id, "replay not finished: {e}");
                None
            }
        }
    }

    /// Drops the running episode (it did not finish): its files are removed.
    pub fn drop_episode(&mut self) {
        self.rerun.end_episode();
        if let Some((_, w)) = self.replay.take() {
            w.discard();
        }
    }
}
