//! The sessions of a server: creating them (each on its own thread), finding, listing and
//! ending them, a limit on how many run at once, and expiry of idle ones.

use super::controller::Driver;
use super::episode::EpisodeRecorder;
use super::runner::{self, now_ms, SessionCommand, Shared};
use crate::catalog::ScenarioCatalog;
use crate::protocol::{Controller, CreateSession, ErrorCode, Scene, SessionInfo, SessionStatus};
use crate::recording::Recorder;
use crate::study::StudyDb;
use pirate_policies::registry::Registry;
use pirate_sim::env::layout::StateSet;
use pirate_sim::env::{Env, EnvConfig};
use pirate_sim::scenario::Scenario;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Limits of a session manager, and the agents its sessions may run.
#[derive(Clone)]
pub struct ManagerConfig {
    /// The agents sessions are driven by (opened once; the bundled models by default).
    pub registry: &'static Registry,
    /// The scenarios sessions may run (the bundled ones by default).
    pub scenarios: Arc<ScenarioCatalog>,
    /// Most sessions running at once.
    pub max_sessions: usize,
    /// A session without viewers and without commands for this long is ended.
    pub idle_timeout: Duration,
    /// Directory each episode is recorded into, its rerun recording and its replay in
    /// `SESSION-eN/` (none: no recordings and no replays).
    pub recordings: Option<PathBuf>,
    /// Rerun gRPC url every session is also streamed to live.
    pub rerun_live: Option<String>,
    /// Most finished replays kept in the recordings directory (the oldest beyond are removed
    /// after each episode); all when `None`.
    pub max_replays: Option<usize>,
}

impl std::fmt::Debug for ManagerConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ManagerConfig")
            .field("agents", &self.registry.names())
            .field("scenarios", &self.scenarios.names())
            .field("max_sessions", &self.max_sessions)
            .field("idle_timeout", &self.idle_timeout)
            .field("recordings", &self.recordings)
            .field("rerun_live", &self.rerun_live)
            .field("max_replays", &self.max_replays)
            .finish()
    }
}

impl Default for ManagerConfig {
    fn default() -> Self {
        Self {
            registry: Registry::bundled(),
            scenarios: Arc::new(ScenarioCatalog::bundled()),
            max_sessions: 16,
            idle_timeout: Duration::from_secs(600),
            recordings: None,
            rerun_live: None,
            max_replays: None,
        }
    }
}

/// Why a session could not be created.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum CreateError {
    /// The request is malformed or names something unknown; `code` is the API error code.
    #[error("{message}")]
    Invalid {
        /// The API error code (`bad_scenario`, `unknown_agent`, …).
        code: ErrorCode,
        /// What is wrong.
        message: String,
    },
    /// The server runs as many sessions as it may.
    #[error("the server already runs {0} sessions, its limit; end one first")]
    Full(usize),
}

/// One running session.
pub struct Session {
    /// The session's id.
    pub id: String,
    /// Frame rate its viewers get (Hz).
    pub frame_hz: f64,
    /// State shared with its thread.
    pub shared: Arc<Shared>,
    commands: Mutex<Sender<SessionCommand>>,
    /// Connected viewers.
    pub viewers: AtomicU32,
    /// Viewer currently holding control (0: nobody).
    controller_holder: AtomicU64,
    last_activity: Mutex<Instant>,
    /// Whether a human sends actions / picks skills in this session.
    pub takes_actions: bool,
    /// Whether a human picks skills in this session.
    pub takes_skills: bool,
    /// The session's thread, joined when the session is removed.
    thread: Mutex<Option<JoinHandle<()>>>,
}

impl Session {
    /// Sends a command to the session thread; false if the thread has ended.
    pub fn send(&self, cmd: SessionCommand) -> bool {
        self.touch();
        self.commands
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .send(cmd)
            .is_ok()
    }

    /// Who drives the session.
    pub fn controller(&self) -> Controller {
        self.shared.info().controller
    }

    /// The session's summary with its current viewer count.
    pub fn info(&self) -> SessionInfo {
        let mut info = self.shared.info();
        info.viewers = self.viewers.load(Ordering::Relaxed);
        info
    }

    /// Marks the session as in use now.
    pub fn touch(&self) {
        *self.last_activity.lock().unwrap_or_else(|e| e.into_inner()) = Instant::now();
    }

    /// Gives control to `viewer` if nobody else holds it; true if `viewer` holds it now.
    pub fn take_control(&self, viewer: u64) -> bool {
        match self
            .controller_holder
            .compare_exchange(0, viewer, Ordering::SeqCst, Ordering::SeqCst)
        {
            Ok(_) => true,
            Err(holder) => holder == viewer,
        }
    }

    /// Releases control if `viewer` holds it; a human's wheels stop at once.
    pub fn release_control(&self, viewer: u64) {
        let released = self
            .controller_holder
            .compare_exchange(viewer, 0, Ordering::SeqCst, Ordering::SeqCst)
            .is_ok();
        if released && self.takes_actions {
            self.send(SessionCommand::StopWheels);
        }
    }

    /// Whether `viewer` holds control.
    pub fn holds_control(&self, viewer: u64) -> bool {
        self.controller_holder.load(Ordering::SeqCst) == viewer
    }

    fn idle_for(&self) -> Duration {
        self.last_activity
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .elapsed()
    }
}

/// All sessions of a server.
pub struct SessionManager {
    sessions: Mutex<HashMap<String, Arc<Session>>>,
    config: ManagerConfig,
    db: Option<Arc<StudyDb>>,
    next_id: AtomicU64,
    next_viewer: AtomicU64,
}

impl SessionManager {
    /// A manager recording trials into `db` (if any).
    pub fn new(config: ManagerConfig, db: Option<Arc<StudyDb>>) -> Self {
        Self {
            sessions: Mutex::new(HashMap::new()),
            config,
            db,
            next_id: AtomicU64::new(1),
            next_viewer: AtomicU64::new(1),
        }
    }

    /// The agents this manager's sessions may run.
    pub fn registry(&self) -> &'static Registry {
        self.config.registry
    }

    /// A fresh viewer id (never 0).
    pub fn viewer_id(&self) -> u64 {
        self.next_viewer.fetch_add(1, Ordering::Relaxed)
    }

    /// The scenarios this manager's sessions may run.
    pub fn scenarios(&self) -> &ScenarioCatalog {
        &self.config.scenarios
    }

    /// The scenario named `name`, or `bad_scenario` listing the server's scenarios.
    fn scenario(&self, name: &str) -> Result<Scenario, CreateError> {
        self.config
            .scenarios
            .get(name)
            .cloned()
            .ok_or_else(|| CreateError::Invalid {
                code: ErrorCode::BadScenario,
                message: format!(
                    "unknown scenario `{}`; this server has: {}",
                    name.escape_debug(),
                    self.config.scenarios.names().join(", ")
                ),
            })
    }

    /// The scene a session on scenario `name` would start on with `seed` (its pipe and the
    /// robot at its start): the preview of a scenario before a session starts.
    pub fn preview(&self, name: &str, seed: u64) -> Result<Scene, CreateError> {
        let sc = self.scenario(name)?;
        let config = EnvConfig {
            state_set: StateSet::Visual,
            ..EnvConfig::default()
        };
        let mut env = Env::new(sc, config).map_err(|e| CreateError::Invalid {
            code: ErrorCode::Internal,
            message: e.to_string(),
        })?;
        env.reset(seed);
        Ok(Scene::from_env("preview", seed, &env))
    }

    /// Creates a session and starts its thread.
    pub fn create(&self, req: &CreateSession) -> Result<Arc<Session>, CreateError> {
        req.validate().map_err(|e| CreateError::Invalid {
            code: e.code(),
            message: e.to_string(),
        })?;
        let invalid =
            |code: ErrorCode| move |message: String| CreateError::Invalid { code, message };
        let sc = self.scenario(&req.scenario)?;
        let controller = Controller::from_request(&req.controller, req.human_master);
        let driver = Driver::build(&controller, self.config.registry)
            .map_err(|(code, message)| CreateError::Invalid { code, message })?;
        {
            let sessions = self.sessions.lock().unwrap_or_else(|e| e.into_inner());
            if sessions.len() >= self.config.max_sessions {
                return Err(CreateError::Full(self.config.max_sessions));
            }
        }
        // Sessions are visual (viewers get the depth image); an agent's model may ask for
        // another image size or the robot frame, and a kinematic model reads the kinematic
        // prefix.
        let agent = self
            .config
            .registry
            .info(&req.controller)
            .map(|info| info.env_config(EnvConfig::default()))
            .unwrap_or_default();
        let config = EnvConfig {
            state_set: StateSet::Visual,
            ..agent
        };
        let mut env =
            Env::new(sc, config).map_err(|e| invalid(ErrorCode::Internal)(e.to_string()))?;
        let seed = req.seed.unwrap_or_else(|| now_ms() as u64 % 1_000_000);
        let n = self.next_id.fetch_add(1, Ordering::Relaxed);
        let id = format!(
            "s{n}-{:08x}",
            (now_ms() as u64).wrapping_mul(2654435761) as u32
        );
        env.reset(seed);
        let scene = Scene::from_env(&id, seed, &env);
        let info = SessionInfo {
            id: id.clone(),
            scenario: req.scenario.clone(),
            seed,
            controller,
            mode: req.mode,
            speed: req.speed,
            operator: req.operator.clone(),
            status: SessionStatus::Running,
            steps: 0,
            sim_time_s: 0.0,
            progress_m: 0.0,
            episodes: 0,
            viewers: 0,
            created_at_ms: now_ms(),
            replay: None,
        };
        let recording = self.config.recordings.as_ref().and_then(|dir| {
            Recorder::new(&id, self.config.rerun_live.as_deref())
                .map(|rerun| EpisodeRecorder::new(&id, dir.clone(), rerun, self.config.max_replays))
                .map_err(|e| tracing::warn!(session = %id, "not recorded: {e}"))
                .ok()
        });
        let shared = Arc::new(Shared::new(info, scene));
        let (tx, rx) = mpsc::channel();
        let session = Arc::new(Session {
            id: id.clone(),
            frame_hz: req.frame_hz.unwrap_or(30.0),
            shared: shared.clone(),
            commands: Mutex::new(tx),
            viewers: AtomicU32::new(0),
            controller_holder: AtomicU64::new(0),
            last_activity: Mutex::new(Instant::now()),
            takes_actions: driver.takes_actions(),
            takes_skills: driver.takes_skills(),
            thread: Mutex::new(None),
        });
        let db = self.db.clone();
        let thread = std::thread::Builder::new()
            .name(format!("session-{id}"))
            .spawn(move || runner::run(env, driver, db, recording, shared, rx))
            .map_err(|e| {
                invalid(ErrorCode::Internal)(format!("cannot start the session thread: {e}"))
            })?;
        *session.thread.lock().unwrap_or_else(|e| e.into_inner()) = Some(thread);
        let mut sessions = self.sessions.lock().unwrap_or_else(|e| e.into_inner());
        if sessions.len() >= self.config.max_sessions {
            session.send(SessionCommand::Stop);
            return Err(CreateError::Full(self.config.max_sessions));
        }
        sessions.insert(id.clone(), session.clone());
        tracing::info!(session = %id, scenario = %req.scenario, controller = %req.controller, "session created");
        Ok(session)
    }

    /// The session with this id.
    pub fn get(&self, id: &str) -> Option<Arc<Session>> {
        self.sessions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(id)
            .cloned()
    }

    /// Every session's summary, oldest first.
    pub fn list(&self) -> Vec<SessionInfo> {
        let mut infos: Vec<SessionInfo> = self
            .sessions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .values()
            .map(|s| s.info())
            .collect();
        infos.sort_by_key(|i| (i.created_at_ms, i.id.clone()));
        infos
    }

    /// Ends and forgets a session; false if there is none with this id. Blocks until the
    /// session's thread is done: an episode it was running is then recorded as aborted and
    /// the recording file written, and the viewers get `session_ended` after its
    /// `episode_ended`.
    pub fn remove(&self, id: &str) -> bool {
        let removed = self
            .sessions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(id);
        match removed {
            Some(s) => {
                s.send(SessionCommand::Stop);
                let thread = s.thread.lock().unwrap_or_else(|e| e.into_inner()).take();
                if let Some(Err(_)) = thread.map(JoinHandle::join) {
                    tracing::error!(session = %id, "the session thread could not be joined");
                }
                let _ = s.shared.events.send(crate::protocol::ServerMessage::Event {
                    event: crate::protocol::EventKind::SessionEnded,
                    detail: "the session was deleted".into(),
                });
                tracing::info!(session = %id, "session ended");
                true
            }
            None => false,
        }
    }

    /// Ends sessions that have had no viewer and no command for the idle timeout; returns
    /// their ids.
    pub fn expire_idle(&self) -> Vec<String> {
        let idle: Vec<String> = self
            .sessions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .values()
            .filter(|s| {
                s.viewers.load(Ordering::Relaxed) == 0 && s.idle_for() > self.config.idle_timeout
            })
            .map(|s| s.id.clone())
            .collect();
        for id in &idle {
            self.remove(id);
        }
        idle
    }

    /// Ends every session (server shutdown).
    pub fn stop_all(&self) {
        let ids: Vec<String> = self
            .sessions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .keys()
            .cloned()
            .collect();
        for id in ids {
            self.remove(&id);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn human(scenario: &str) -> CreateSession {
        CreateSession::new(scenario, "human")
    }

    #[test]
    fn idle_sessions_without_viewers_expire_and_the_limit_holds() {
        let m = SessionManager::new(
            ManagerConfig {
                max_sessions: 2,
                idle_timeout: Duration::from_millis(20),
                ..ManagerConfig::default()
            },
            None,
        );
        let watched = m.create(&human("straight-2m")).unwrap();
        let idle = m.create(&human("straight-2m")).unwrap();
        assert_eq!(
            m.create(&human("straight-2m")).err(),
            Some(CreateError::Full(2))
        );
        watched.viewers.fetch_add(1, Ordering::Relaxed);
        std::thread::sleep(Duration::from_millis(50));
        assert_eq!(m.expire_idle(), vec![idle.id.clone()]);
        assert!(m.get(&idle.id).is_none());
        assert!(m.get(&watched.id).is_some());
        assert!(m.create(&human("straight-2m")).is_ok());
        m.stop_all();
        assert!(m.list().is_empty());
    }

    #[test]
    fn sessions_run_the_agents_of_the_managers_own_registry() {
        let empty = std::env::temp_dir().join(format!("pirate-no-models-{}", std::process::id()));
        std::fs::create_dir_all(&empty).unwrap();
        let builtins: &'static Registry = Box::leak(Box::new(Registry::open(&empty).unwrap()));
        let m = SessionManager::new(
            ManagerConfig {
                registry: builtins,
                ..ManagerConfig::default()
            },
            None,
        );
        assert!(m
            .create(&CreateSession::new("straight-2m", "scripted"))
            .is_ok());
        match m.create(&CreateSession::new("straight-2m", "hrl-visual")) {
            Err(CreateError::Invalid { code, .. }) => assert_eq!(code, ErrorCode::UnknownAgent),
            other => panic!("{:?}", other.map(|s| s.id.clone())),
        }
        let bundled = SessionManager::new(ManagerConfig::default(), None);
        assert!(bundled
            .create(&CreateSession::new("straight-2m", "hrl-visual"))
            .is_ok());
        m.stop_all();
        bundled.stop_all();
        let _ = std::fs::remove_dir_all(&empty);
    }

    #[test]
    fn unknown_scenarios_and_agents_are_refused_with_their_code() {
        let m = SessionManager::new(ManagerConfig::default(), None);
        let err = |req: CreateSession| match m.create(&req) {
            Err(CreateError::Invalid { code, .. }) => code,
            other => panic!("{:?}", other.map(|s| s.id.clone())),
        };
        assert_eq!(err(human("no-such-pipe")), ErrorCode::BadScenario);
        assert_eq!(
            err(CreateSession::new("straight-2m", "nobody")),
            ErrorCode::UnknownAgent
        );
        let mut master = CreateSession::new("straight-2m", "naive-drive");
        master.human_master = true;
        assert_eq!(err(master), ErrorCode::Conflict);
    }
}
