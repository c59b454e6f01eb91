//! One session's simulation thread: steps the environment at real time × speed, applies the
//! commands its controller holder sends, publishes the latest frame and records each finished
//! episode as a trial. An episode still running when the session is stopped is recorded as
//! `aborted` (when it took a step), and the recording is written to its file either way.
//!
//! The thread is the one owner of the session's state: it holds the [`SessionInfo`] and
//! publishes a copy after every change; everyone else reads the published copy.

use super::controller::Driver;
use super::episode::EpisodeRecorder;
use crate::protocol::replay::{MarkKind, ReplayInfo};
use crate::protocol::{
    ControlCommand, EventKind, Frame, Scene, ServerMessage, SessionInfo, SessionStatus,
};
use crate::study::{NewTrial, StudyDb};
use pirate_policies::skill::Skill;
use pirate_policies::Context;
use pirate_sim::env::{Action, EndReason, Env};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::{broadcast, watch};

/// A command for the session thread.
#[derive(Clone, Debug, PartialEq)]
pub enum SessionCommand {
    /// A human's 12-D action (validated).
    Action(Action),
    /// A human master's skill pick.
    Skill(Skill),
    /// Pause, resume, reset or single-step.
    Control(ControlCommand),
    /// A new real-time factor (validated).
    Speed(f64),
    /// The human let go of control: stop the wheels now (joints keep their command).
    StopWheels,
    /// End the session: an episode still running is recorded as aborted.
    Stop,
}

/// A published frame, serialised to JSON by the first viewer that sends it and shared by
/// the others: a session nobody watches serialises nothing.
pub struct PublishedFrame {
    message: ServerMessage,
    text: std::sync::OnceLock<String>,
}

impl PublishedFrame {
    /// The frame's JSON text.
    pub fn text(&self) -> &str {
        self.text.get_or_init(|| self.message.to_json())
    }
}

/// State the session thread shares with the HTTP and WebSocket handlers.
pub struct Shared {
    /// The session's summary as the thread last published it.
    info: watch::Sender<SessionInfo>,
    /// The latest frame: viewers read it at their own rate and never queue frames.
    pub frames: watch::Sender<Option<Arc<PublishedFrame>>>,
    /// Events for every viewer (episode ended, session error).
    pub events: broadcast::Sender<ServerMessage>,
    /// The scene of the current episode.
    pub scene: Mutex<Arc<ServerMessage>>,
}

impl Shared {
    /// Shared state for a session starting with `info` and `scene`.
    pub fn new(info: SessionInfo, scene: Scene) -> Self {
        Self {
            info: watch::channel(info).0,
            frames: watch::channel(None).0,
            events: broadcast::channel(64).0,
            scene: Mutex::new(Arc::new(ServerMessage::Scene(scene))),
        }
    }

    /// A copy of the session's summary as last published.
    pub fn info(&self) -> SessionInfo {
        self.info.borrow().clone()
    }

    /// The scene message of the current episode.
    pub fn scene(&self) -> Arc<ServerMessage> {
        self.scene.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    fn event(&self, event: EventKind, detail: String) {
        let _ = self.events.send(ServerMessage::Event { event, detail });
    }
}

/// Milliseconds since the Unix epoch.
pub fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

/// The session thread's state.
struct Runner {
    info: SessionInfo,
    env: Env,
    driver: Driver,
    db: Option<Arc<StudyDb>>,
    recording: Option<EpisodeRecorder>,
    shared: Arc<Shared>,
    obs: Vec<f32>,
    paused: bool,
    seq: u64,
    /// Operator inputs of the episode: actions that differ from the one before, skill picks.
    inputs: u32,
    /// The operator's last action this episode (all zeros before the first).
    last_action: Action,
    reward: f32,
    skill: Option<Skill>,
    started_ms: i64,
    started: Instant,
    /// Wall time and simulated time at which real-time pacing was last anchored.
    anchor: (Instant, f64),
}

/// Runs a session until it is told to stop; a panic inside ends the session with an error
/// event instead of taking the server down.
pub fn run(
    env: Env,
    driver: Driver,
    db: Option<Arc<StudyDb>>,
    recording: Option<EpisodeRecorder>,
    shared: Arc<Shared>,
    commands: Receiver<SessionCommand>,
) {
    let id = shared.info().id;
    let shared_after = shared.clone();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let mut r = Runner::new(env, driver, db, recording, shared);
        r.run(&commands);
    }));
    if let Err(panic) = outcome {
        let msg = panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "unknown panic".into());
        tracing::error!(session = %id, "session thread panicked: {msg}");
        shared_after
            .info
            .send_modify(|i| i.status = SessionStatus::Ended);
        shared_after.event(EventKind::SessionError, format!("session failed: {msg}"));
    }
}

impl Runner {
    fn new(
        mut env: Env,
        mut driver: Driver,
        db: Option<Arc<StudyDb>>,
        recording: Option<EpisodeRecorder>,
        shared: Arc<Shared>,
    ) -> Self {
        let info = shared.info();
        let (obs, _) = env.reset(info.seed);
        driver.reset(info.seed);
        let sim = env.info().sim_time_s as f64;
        let mut r = Self {
            info,
            env,
            driver,
            db,
            recording,
            shared,
            obs,
            paused: false,
            seq: 0,
            inputs: 0,
            last_action: [0.0; 12],
            reward: 0.0,
            skill: None,
            started_ms: now_ms(),
            started: Instant::now(),
            anchor: (Instant::now(), sim),
        };
        r.begin_recording(&r.shared.scene());
        r.publish();
        r
    }

    fn run(&mut self, commands: &Receiver<SessionCommand>) {
        loop {
            let cmd = if self.paused || self.ended() {
                match commands.recv() {
                    Ok(c) => Some(c),
                    Err(_) => return self.stop(),
                }
            } else {
                let wait = self.until_next_step();
                match commands.recv_timeout(wait) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => None,
                    Err(RecvTimeoutError::Disconnected) => return self.stop(),
                }
            };
            match cmd {
                Some(SessionCommand::Stop) => return self.stop(),
                Some(c) => self.apply(c),
                None => self.step(),
            }
        }
    }

    /// The session ends: an episode that is still running and took a step is finished as
    /// `aborted` (a trial, its recording and replay written); one that took no step is
    /// dropped.
    fn stop(&mut self) {
        if !self.ended() && self.env.info().steps > 0 {
            self.finish(EndReason::Aborted, None);
        } else if let Some(r) = &mut self.recording {
            r.drop_episode();
        }
    }

    /// Starts recording the episode on the scene message `scene`.
    fn begin_recording(&mut self, scene: &ServerMessage) {
        if let (Some(r), ServerMessage::Scene(sc)) = (&mut self.recording, scene) {
            r.begin(sc, &scene.to_json());
        }
    }

    /// Records a mark at the next frame.
    fn mark(&mut self, kind: MarkKind, text: &str) {
        let sim = self.env.info().sim_time_s;
        if let Some(r) = &mut self.recording {
            r.mark(kind, text, sim);
        }
    }

    /// Whether the episode has ended.
    fn ended(&self) -> bool {
        self.info.status == SessionStatus::Ended
    }

    /// Wall time until the next control step is due at real time × speed.
    fn until_next_step(&self) -> Duration {
        let sim = self.env.info().sim_time_s as f64;
        let due = self.anchor.0
            + Duration::from_secs_f64(((sim - self.anchor.1) / self.info.speed).max(0.0));
        due.saturating_duration_since(Instant::now())
    }

    fn reanchor(&mut self) {
        self.anchor = (Instant::now(), self.env.info().sim_time_s as f64);
    }

    fn apply(&mut self, cmd: SessionCommand) {
        match cmd {
            SessionCommand::Action(a) => {
                if a != self.last_action {
                    self.inputs += 1;
                    self.last_action = a;
                }
                self.driver.set_action(a, Instant::now());
            }
            SessionCommand::Skill(s) => {
                self.inputs += 1;
                self.driver.set_skill(s);
            }
            SessionCommand::Speed(f) => {
                self.info.speed = f;
                self.reanchor();
                self.publish();
            }
            SessionCommand::Control(ControlCommand::Pause) => {
                self.paused = true;
                self.publish();
            }
            SessionCommand::Control(ControlCommand::Resume) => {
                self.paused = false;
                self.reanchor();
                self.publish();
            }
            SessionCommand::Control(ControlCommand::Step) => {
                self.paused = true;
                self.step();
            }
            SessionCommand::Control(ControlCommand::Reset) => self.reset(),
            SessionCommand::StopWheels => self.driver.stop_wheels(),
            SessionCommand::Stop => {}
        }
    }

    fn reset(&mut self) {
        let (obs, _) = self.env.reset(self.info.seed);
        self.obs = obs;
        self.driver.reset(self.info.seed);
        self.info.status = SessionStatus::Running;
        self.inputs = 0;
        self.last_action = [0.0; 12];
        self.reward = 0.0;
        self.skill = None;
        self.started_ms = now_ms();
        self.started = Instant::now();
        self.reanchor();
        let scene = Arc::new(ServerMessage::Scene(Scene::from_env(
            &self.info.id,
            self.info.seed,
            &self.env,
        )));
        *self.shared.scene.lock().unwrap_or_else(|e| e.into_inner()) = scene.clone();
        self.begin_recording(&scene);
        let _ = self.shared.events.send((*scene).clone());
        self.publish();
    }

    fn step(&mut self) {
        if self.ended() {
            return;
        }
        let ctx = Context {
            obs: &self.obs,
            env: &self.env,
        };
        let command = match self.driver.act(&ctx, Instant::now()) {
            Ok(c) => c,
            Err(e) => {
                self.finish(EndReason::PolicyError, Some(e.to_string()));
                return;
            }
        };
        let step = match self.env.step(&command.actuation) {
            Ok(step) => step,
            Err(e) => {
                self.finish(EndReason::Diverged, Some(e.to_string()));
                return;
            }
        };
        self.obs = step.obs;
        self.reward = step.reward;
        if command.skill != self.skill {
            self.skill = command.skill;
            if let Some(s) = self.skill {
                self.mark(MarkKind::Skill, s.name());
            }
        }
        match step.info.end {
            Some(reason) => self.finish(reason, step.info.end_detail),
            None => self.publish(),
        }
    }

    /// Ends the episode: records the trial, publishes the last frame, tells the viewers.
    fn finish(&mut self, reason: EndReason, detail: Option<String>) {
        self.info.status = SessionStatus::Ended;
        self.info.episodes += 1;
        let end = self.env.info();
        let trial = NewTrial {
            session_id: self.info.id.clone(),
            operator: self.info.operator.clone().unwrap_or_default(),
            scenario: self.info.scenario.clone(),
            seed: self.info.seed,
            controller: self.info.controller.clone(),
            mode: self.info.mode,
            distance_m: end.progress_m as f64,
            success: reason == EndReason::Success,
            steps: end.steps,
            sim_s: end.sim_time_s as f64,
            wall_s: self.started.elapsed().as_secs_f64(),
            inputs: self.inputs,
            end_reason: reason,
            end_detail: detail.clone(),
            started_at_ms: self.started_ms,
            ended_at_ms: now_ms(),
            replay: self
                .recording
                .as_ref()
                .and_then(|r| r.current().map(str::to_string)),
        };
        let trial_id = self.db.as_ref().and_then(|db| {
            db.record(&trial)
                .map_err(
                    |e| tracing::error!(session = %self.info.id, "could not record the trial: {e}"),
                )
                .ok()
        });
        self.mark(
            MarkKind::Event,
            &format!("episode ended: {}", trial.reason_text()),
        );
        self.publish();
        if let Some(r) = &mut self.recording {
            let info = &self.info;
            let replay = r.finish(|id| ReplayInfo {
                id: id.to_string(),
                session_id: info.id.clone(),
                episode: info.episodes,
                scenario: info.scenario.clone(),
                seed: info.seed,
                controller: info.controller.clone(),
                mode: info.mode,
                operator: info.operator.clone(),
                trial_id,
                frames: 0,
                steps: end.steps,
                sim_time_s: end.sim_time_s,
                distance_m: end.progress_m,
                end_reason: reason,
                end_detail: detail.clone(),
                marks: Vec::new(),
                recording: format!("/api/replays/{id}/recording.rrd"),
            });
            if replay.is_some() {
                self.info.replay = replay;
                self.shared.info.send_replace(self.info.clone());
            }
        }
        let _ = self.shared.events.send(ServerMessage::EpisodeEnded {
            trial_id,
            success: trial.success,
            distance_m: end.progress_m,
            network_length_m: end.network_length_m,
            steps: end.steps,
            reason,
            detail,
        });
    }

    fn status(&self) -> SessionStatus {
        if self.ended() {
            SessionStatus::Ended
        } else if self.paused {
            SessionStatus::Paused
        } else {
            SessionStatus::Running
        }
    }

    /// Publishes the latest frame and updates the session summary.
    fn publish(&mut self) {
        self.seq += 1;
        let status = self.status();
        let frame = Frame::capture(
            &self.env,
            self.seq,
            self.reward,
            self.skill,
            status,
            &self.info.controller,
            self.inputs,
            true,
        );
        let message = ServerMessage::Frame(frame);
        let text = std::sync::OnceLock::new();
        if let (Some(r), ServerMessage::Frame(frame)) = (&mut self.recording, &message) {
            r.frame(text.get_or_init(|| message.to_json()), frame);
        }
        let episode = self.env.info();
        self.info.status = status;
        self.info.steps = episode.steps;
        self.info.sim_time_s = episode.sim_time_s;
        self.info.progress_m = episode.progress_m;
        self.shared.info.send_replace(self.info.clone());
        self.shared
            .frames
            .send_replace(Some(Arc::new(PublishedFrame { message, text })));
    }
}
