//! [`ReplayWriter`]: appends one episode's frames, plotted values and marks to its directory
//! while the episode runs, through fixed-size buffers, and writes its info when it ends.

use super::files;
use crate::protocol::replay::{series_row, Mark, MarkKind, ReplayInfo};
use crate::protocol::Frame;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The open files of one episode's replay.
pub struct ReplayWriter {
    dir: PathBuf,
    frames: BufWriter<File>,
    index: BufWriter<File>,
    series: BufWriter<File>,
    marks: BufWriter<File>,
    /// Bytes written to `frames.ndjson`.
    offset: u64,
    /// Frames written.
    count: u64,
}

/// Creates `dir/name` for appending.
fn create(dir: &Path, name: &str) -> std::io::Result<BufWriter<File>> {
    Ok(BufWriter::new(File::create(dir.join(name))?))
}

impl ReplayWriter {
    /// Starts the replay in `dir` (created, emptied of an earlier replay's files) with the
    /// episode's scene message `scene_json`.
    pub fn create(dir: &Path, scene_json: &str) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let _ = std::fs::remove_file(dir.join(files::META));
        std::fs::write(dir.join(files::SCENE), scene_json)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            frames: create(dir, files::FRAMES)?,
            index: create(dir, files::INDEX)?,
            series: create(dir, files::SERIES)?,
            marks: create(dir, files::MARKS)?,
            offset: 0,
            count: 0,
        })
    }

    /// The replay's directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.count
    }

    /// Appends `frame`, whose JSON message is `text` (one line, as the viewers get it).
    pub fn frame(&mut self, text: &str, frame: &Frame) -> std::io::Result<()> {
        self.index.write_all(&self.offset.to_le_bytes())?;
        self.frames.write_all(text.as_bytes())?;
        self.frames.write_all(b"\n")?;
        self.offset += text.len() as u64 + 1;
        for v in series_row(frame) {
            self.series.write_all(&v.to_le_bytes())?;
        }
        self.count += 1;
        Ok(())
    }

    /// Appends a mark pointing at the next frame written, at simulated time `sim_time_s`.
    pub fn mark(&mut self, kind: MarkKind, text: &str, sim_time_s: f32) -> std::io::Result<()> {
        let mark = Mark {
            frame: self.count,
            sim_time_s,
            kind,
            text: text.to_string(),
        };
        let line = serde_json::to_string(&mark).map_err(std::io::Error::other)?;
        writeln!(self.marks, "{line}")
    }

    /// Finishes the replay: flushes every file and writes `info` (its `frames` and `marks`
    /// filled in from what was written) as `meta.json`, renamed into place so that a replay
    /// is either finished or has no info.
    pub fn finish(mut self, mut info: ReplayInfo) -> std::io::Result<ReplayInfo> {
        for w in [
            &mut self.frames,
            &mut self.index,
            &mut self.series,
            &mut self.marks,
        ] {
            w.flush()?;
        }
        let mut marks = Vec::new();
        for line in BufReader::new(File::open(self.dir.join(files::MARKS))?).lines() {
            marks.push(serde_json::from_str(&line?).map_err(std::io::Error::other)?);
        }
        info.frames = self.count;
        info.marks = marks;
        let text = serde_json::to_string(&info).map_err(std::io::Error::other)?;
        let tmp = self.dir.join("meta.json.tmp");
        std::fs::write(&tmp, text)?;
        std::fs::rename(&tmp, self.dir.join(files::META))?;
        Ok(info)
    }

    /// Drops the replay of an episode that did not finish (reset midway, or no step taken).
    pub fn discard(self) {
        let dir = self.dir.clone();
        drop(self);
        if let Err(e) = std::fs::remove_dir_all(&dir) {
            tracing::warn!("cannot remove {}: {e}", dir.display());
        }
    }
}
