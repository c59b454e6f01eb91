//! One session's simulation thread: steps the environment at real time × speed, applies the
//! commands its controller holder sends, publishes the latest frame and records each finished
//! episode as a trial.

use super::controller::Controller;
use crate::protocol::{
    ControlCommand, EventKind, Frame, Mode, Scene, ServerMessage, SessionInfo, SessionStatus,
};
use crate::recording::Recorder;
use crate::study::{NewTrial, StudyDb};
use pirate_policies::skill::Skill;
use pirate_policies::Context;
use pirate_sim::env::{Action, EndReason, Env};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::{broadcast, watch};

/// What a session is: fixed when it is created.
#[derive(Clone, Debug)]
pub struct SessionSpec {
    /// Session id.
    pub id: String,
    /// Scenario name.
    pub scenario: String,
    /// Episode seed (the network of a dynamic scenario, noise).
    pub seed: u64,
    /// `human` or the agent's name.
    pub controller: String,
    /// Whether a human picks the agent's skills.
    pub human_master: bool,
    /// Free play or a study trial.
    pub mode: Mode,
    /// Who operates (study mode), if anyone said.
    pub operator: Option<String>,
}

impl SessionSpec {
    /// The fixed part of a new session's summary.
    pub fn of(info: &SessionInfo) -> Self {
        Self {
            id: info.id.clone(),
            scenario: info.scenario.clone(),
            seed: info.seed,
            controller: info.controller.clone(),
            human_master: info.human_master,
            mode: info.mode,
            operator: info.operator.clone(),
        }
    }
}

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
    /// End the session.
    Stop,
}

/// State the session thread shares with the HTTP and WebSocket handlers.
pub struct Shared {
    /// The session's summary, updated every step.
    pub info: Mutex<SessionInfo>,
    /// The latest frame: viewers read it at their own rate and never queue frames.
    pub frames: watch::Sender<Option<Arc<ServerMessage>>>,
    /// Events for every viewer (episode ended, session error).
    pub events: broadcast::Sender<ServerMessage>,
    /// The scene of the current episode.
    pub scene: Mutex<Arc<ServerMessage>>,
}

impl Shared {
    /// Shared state for a session starting with `info` and `scene`.
    pub fn new(info: SessionInfo, scene: Scene) -> Self {
        Self {
            info: Mutex::new(info),
            frames: watch::channel(None).0,
            events: broadcast::channel(64).0,
            scene: Mutex::new(Arc::new(ServerMessage::Scene(scene))),
        }
    }

    /// A copy of the session's summary.
    pub fn info(&self) -> SessionInfo {
        self.info.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// The scene message of the current episode.
    pub fn scene(&self) -> Arc<ServerMessage> {
        self.scene.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    fn update(&self, f: impl FnOnce(&mut SessionInfo)) {
        f(&mut self.info.lock().unwrap_or_else(|e| e.into_inner()));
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
    spec: SessionSpec,
    env: Env,
    controller: Controller,
    db: Option<Arc<StudyDb>>,
    recorder: Option<Recorder>,
    shared: Arc<Shared>,
    obs: Vec<f32>,
    speed: f64,
    paused: bool,
    ended: bool,
    seq: u64,
    inputs: u32,
    reward: f32,
    skill: Option<Skill>,
    started_ms: i64,
    started: Instant,
    /// Wall time and simulated time at which real-time pacing was last anchored.
    anchor: (Instant, f64),
}

/// Runs a session until it is told to stop; a panic inside ends the session with an error
/// event instead of taking the server down.
#[allow(clippy::too_many_arguments)]
pub fn run(
    spec: SessionSpec,
    env: Env,
    controller: Controller,
    speed: f64,
    db: Option<Arc<StudyDb>>,
    recorder: Option<Recorder>,
    shared: Arc<Shared>,
    commands: Receiver<SessionCommand>,
) {
    let id = spec.id.clone();
    let shared_after = shared.clone();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let mut r = Runner::new(spec, env, controller, speed, db, recorder, shared);
        r.run(&commands);
    }));
    if let Err(panic) = outcome {
        let msg = panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "unknown panic".into());
        tracing::error!(session = %id, "session thread panicked: {msg}");
        shared_after.update(|i| i.status = SessionStatus::Ended);
        shared_after.event(EventKind::SessionError, format!("session failed: {msg}"));
    }
}

impl Runner {
    fn new(
        spec: SessionSpec,
        mut env: Env,
        mut controller: Controller,
        speed: f64,
        db: Option<Arc<StudyDb>>,
        recorder: Option<Recorder>,
        shared: Arc<Shared>,
    ) -> Self {
        let (obs, _) = env.reset(spec.seed);
        controller.reset(spec.seed);
        let sim = env.info().sim_time_s as f64;
        let mut r = Self {
            spec,
            env,
            controller,
            db,
            recorder,
            shared,
            obs,
            speed,
            paused: false,
            ended: false,
            seq: 0,
            inputs: 0,
            reward: 0.0,
            skill: None,
            started_ms: now_ms(),
            started: Instant::now(),
            anchor: (Instant::now(), sim),
        };
        r.publish();
        r
    }

    fn run(&mut self, commands: &Receiver<SessionCommand>) {
        loop {
            let cmd = if self.paused || self.ended {
                match commands.recv() {
                    Ok(c) => Some(c),
                    Err(_) => return,
                }
            } else {
                let wait = self.until_next_step();
                match commands.recv_timeout(wait) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => None,
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            };
            match cmd {
                Some(SessionCommand::Stop) => return,
                Some(c) => self.apply(c),
                None => self.step(),
            }
        }
    }

    /// Wall time until the next control step is due at real time × speed.
    fn until_next_step(&self) -> Duration {
        let sim = self.env.info().sim_time_s as f64;
        let due =
            self.anchor.0 + Duration::from_secs_f64(((sim - self.anchor.1) / self.speed).max(0.0));
        due.saturating_duration_since(Instant::now())
    }

    fn reanchor(&mut self) {
        self.anchor = (Instant::now(), self.env.info().sim_time_s as f64);
    }

    fn apply(&mut self, cmd: SessionCommand) {
        match cmd {
            SessionCommand::Action(a) => {
                self.inputs += 1;
                self.controller.set_action(a, Instant::now());
            }
            SessionCommand::Skill(s) => {
                self.inputs += 1;
                self.controller.set_skill(s);
            }
            SessionCommand::Speed(f) => {
                self.speed = f;
                self.shared.update(|i| i.speed = f);
                self.reanchor();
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
            SessionCommand::StopWheels => self.controller.stop_wheels(),
            SessionCommand::Stop => {}
        }
    }

    fn reset(&mut self) {
        let (obs, _) = self.env.reset(self.spec.seed);
        self.obs = obs;
        self.controller.reset(self.spec.seed);
        self.ended = false;
        self.inputs = 0;
        self.reward = 0.0;
        self.skill = None;
        self.started_ms = now_ms();
        self.started = Instant::now();
        self.reanchor();
        let scene = Arc::new(ServerMessage::Scene(Scene::from_env(
            &self.spec.id,
            self.spec.seed,
            &self.env,
        )));
        *self.shared.scene.lock().unwrap_or_else(|e| e.into_inner()) = scene.clone();
        if let Some(r) = &self.recorder {
            r.event("reset");
        }
        let _ = self.shared.events.send((*scene).clone());
        self.publish();
    }

    fn step(&mut self) {
        if self.ended {
            return;
        }
        let ctx = Context {
            obs: &self.obs,
            env: &self.env,
        };
        let command = match self.controller.act(&ctx, Instant::now()) {
            Ok(c) => c,
            Err(e) => {
                self.finish(format!("policy error: {e}"), false);
                return;
            }
        };
        self.env.set_control_modes(&command.modes);
        let step = self.env.step(&command.action);
        self.obs = step.obs;
        self.reward = step.reward;
        if command.skill != self.skill {
            self.skill = command.skill;
            if let (Some(r), Some(s)) = (&self.recorder, self.skill) {
                r.event(&format!("skill: {}", s.name()));
            }
        }
        if step.terminated || step.truncated {
            let success = step.info.end == Some(EndReason::Success);
            let reason = step
                .info
                .end
                .as_ref()
                .map_or_else(|| "ended".to_string(), |e| format!("{e:?}"));
            self.finish(reason, success);
        } else {
            self.publish();
        }
    }

    /// Ends the episode: records the trial, tells the viewers, publishes the last frame.
    fn finish(&mut self, reason: String, success: bool) {
        self.ended = true;
        let info = self.env.info();
        let trial = NewTrial {
            session_id: self.spec.id.clone(),
            operator: self.spec.operator.clone().unwrap_or_default(),
            scenario: self.spec.scenario.clone(),
            seed: self.spec.seed,
            controller: self.controller_label(),
            mode: match self.spec.mode {
                Mode::Free => "free".into(),
                Mode::Study => "study".into(),
            },
            distance_m: info.progress_m as f64,
            success,
            steps: info.steps,
            sim_s: info.sim_time_s as f64,
            wall_s: self.started.elapsed().as_secs_f64(),
            inputs: self.inputs,
            end_reason: reason.clone(),
            started_at_ms: self.started_ms,
            ended_at_ms: now_ms(),
        };
        if let Some(db) = &self.db {
            if let Err(e) = db.record(&trial) {
                tracing::error!(session = %self.spec.id, "could not record the trial: {e}");
            }
        }
        self.shared.update(|i| i.episodes += 1);
        self.publish();
        if let Some(r) = &self.recorder {
            r.event(&format!("episode ended: {reason}"));
            r.flush();
            if let Err(e) = r.save() {
                tracing::warn!(session = %self.spec.id, "{e}");
            }
        }
        self.shared.event(
            EventKind::EpisodeEnded,
            format!(
                "{reason}: {:.3} m of {:.3} m in {} steps",
                info.progress_m, info.network_length_m, info.steps
            ),
        );
    }

    /// The controller as the study database names it.
    fn controller_label(&self) -> String {
        if self.spec.human_master {
            format!("human-master:{}", self.spec.controller)
        } else {
            self.spec.controller.clone()
        }
    }

    fn status(&self) -> SessionStatus {
        if self.ended {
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
            &self.controller_label(),
            self.inputs,
            true,
        );
        if let Some(r) = &self.recorder {
            r.frame(&frame);
        }
        let info = self.env.info();
        self.shared.update(|i| {
            i.status = status;
            i.steps = info.steps;
            i.sim_time_s = info.sim_time_s;
            i.progress_m = info.progress_m;
        });
        self.shared
            .frames
            .send_replace(Some(Arc::new(ServerMessage::Frame(frame))));
    }
}
