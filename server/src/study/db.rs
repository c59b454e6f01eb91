//! The study database: a SQLite file that stores trials and answers queries over them.
//!
//! One [`StudyDb`] owns one connection behind a mutex, so it can be shared between the
//! server's tasks (`Arc<StudyDb>`); every call takes the lock for the duration of one
//! statement or transaction.

use super::results::{ControllerResults, ScenarioResults};
use super::trial::{InvalidTrial, NewTrial, Trial, TrialFilter};
use crate::protocol::{Controller, ControllerKind, Mode};
use pirate_sim::env::EndReason;
use rusqlite::types::{Assign, FromSql, FromSqlError, FromSqlResult, ToSql, ValueRef};
use rusqlite::{named_params, Connection, Row, TransactionBehavior};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::Duration;
use thiserror::Error;

/// The schema version this build writes and reads, kept in SQLite's `user_version` pragma.
/// A new file starts at 0 and is migrated up; a file with a higher version is refused.
pub const SCHEMA_VERSION: i32 = 3;

/// `MIGRATIONS[v]` takes a database from schema version `v` to `v + 1`.
const MIGRATIONS: [&str; SCHEMA_VERSION as usize] = [
    // Version 1: the trials table.
    "CREATE TABLE trials (
        id            INTEGER PRIMARY KEY,
        session_id    TEXT    NOT NULL,
        operator      TEXT    NOT NULL,
        scenario      TEXT    NOT NULL CHECK (scenario <> ''),
        seed          INTEGER NOT NULL,
        controller    TEXT    NOT NULL CHECK (controller <> ''),
        mode          TEXT    NOT NULL CHECK (mode IN ('free', 'study')),
        distance_m    REAL    NOT NULL CHECK (distance_m >= 0),
        success       INTEGER NOT NULL CHECK (success IN (0, 1)),
        steps         INTEGER NOT NULL CHECK (steps >= 0),
        sim_s         REAL    NOT NULL CHECK (sim_s >= 0),
        wall_s        REAL    NOT NULL CHECK (wall_s >= 0),
        inputs        INTEGER NOT NULL CHECK (inputs >= 0),
        end_reason    TEXT    NOT NULL,
        started_at_ms INTEGER NOT NULL,
        ended_at_ms   INTEGER NOT NULL
    ) STRICT;
    CREATE INDEX trials_scenario_controller ON trials (scenario, controller);",
    // Version 2: typed controllers and end reasons. The kind of controller gets its own
    // column (a human master over NAME was stored as `human-master:NAME`), and end reasons
    // become snake_case codes with their detail beside them (they were stored as Rust debug
    // text: `StepLimit`, `Diverged("…")`, or `policy error: …`).
    "ALTER TABLE trials ADD COLUMN controller_kind TEXT NOT NULL DEFAULT 'agent'
        CHECK (controller_kind IN ('human', 'agent', 'human_master'));
    ALTER TABLE trials ADD COLUMN end_detail TEXT;
    UPDATE trials SET controller_kind = 'human' WHERE controller = 'human';
    UPDATE trials SET controller_kind = 'human_master', controller = substr(controller, 14)
        WHERE controller LIKE 'human-master:%';
    UPDATE trials SET end_detail = substr(end_reason, 11, length(end_reason) - 12),
        end_reason = 'diverged' WHERE end_reason LIKE 'Diverged(\"%\")';
    UPDATE trials SET end_detail = substr(end_reason, 15), end_reason = 'policy_error'
        WHERE end_reason LIKE 'policy error: %';
    UPDATE trials SET end_reason = 'success' WHERE end_reason = 'Success';
    UPDATE trials SET end_reason = 'step_limit' WHERE end_reason = 'StepLimit';
    UPDATE trials SET end_detail = end_reason, end_reason = 'policy_error'
        WHERE end_reason NOT IN ('success', 'step_limit', 'diverged', 'policy_error');
    DROP INDEX trials_scenario_controller;
    CREATE INDEX trials_scenario_controller ON trials (scenario, controller_kind, controller);",
    // Version 3: the replay of each trial's episode (`SESSION-eN`), null for trials recorded
    // before replays existed or by a server recording none.
    "ALTER TABLE trials ADD COLUMN replay TEXT;",
];

/// A snake_case code stored as TEXT: an enum of the protocol written and read by its code.
trait Code: Sized + Copy {
    /// The stored text.
    fn code(self) -> &'static str;
    /// The value stored as `code`.
    fn parse(code: &str) -> Option<Self>;
}

/// Each of these enums is stored by its `as_str` code and read back with `from_code`.
macro_rules! stored_by_code {
    ($($t:ty),*) => {$(
        impl Code for $t {
            fn code(self) -> &'static str {
                self.as_str()
            }
            fn parse(code: &str) -> Option<Self> {
                <$t>::from_code(code)
            }
        }
    )*};
}

stored_by_code!(EndReason, Mode, ControllerKind);

/// A [`Code`] as a SQL value.
struct Sql<T>(T);

impl<T: Code> ToSql for Sql<T> {
    fn to_sql(&self, a: Assign) -> rusqlite::Result<()> {
        self.0.code().to_sql(a)
    }
}

impl<T: Code> FromSql for Sql<T> {
    fn column_result(value: ValueRef<'_>) -> FromSqlResult<Self> {
        let text = value.as_str()?;
        T::parse(text).map(Sql).ok_or_else(|| {
            FromSqlError::Other(format!("`{}` is not a known code", text.escape_debug()).into())
        })
    }
}

/// How long a call waits for another process holding the file's write lock.
const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

/// What went wrong with the study database.
#[derive(Error, Debug)]
pub enum StudyError {
    /// The directory meant to hold the database file could not be created.
    #[error("cannot create directory {} for the study database: {source}", .dir.display())]
    CreateDir {
        /// The directory.
        dir: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The database file could not be opened or created.
    #[error("cannot open study database {}: {source}", .path.display())]
    Open {
        /// The database file.
        path: PathBuf,
        /// The underlying error.
        source: rusqlite::Error,
    },
    /// The file's schema version is one this build does not know (written by a newer build).
    #[error(
        "study database {} has schema version {found}, but this build reads versions 0 to \
         {supported}; it was probably written by a newer pirate: upgrade, or use another file",
        .path.display()
    )]
    UnsupportedSchema {
        /// The database file.
        path: PathBuf,
        /// The version found in the file.
        found: i32,
        /// The newest version this build knows ([`SCHEMA_VERSION`]).
        supported: i32,
    },
    /// A trial was refused before anything was written.
    #[error("cannot record trial: {0}")]
    InvalidTrial(#[from] InvalidTrial),
    /// A SQLite operation on an open database failed.
    #[error("study database {location}: cannot {action}: {source}")]
    Sqlite {
        /// The database file, or `:memory:`.
        location: String,
        /// What was being done, e.g. `record a trial`.
        action: &'static str,
        /// The underlying error.
        source: rusqlite::Error,
    },
}

/// The store of trials: one SQLite database, shared by reference between threads.
#[derive(Debug)]
pub struct StudyDb {
    conn: Mutex<Connection>,
    path: Option<PathBuf>,
}

// The server shares one `StudyDb` between its tasks.
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<StudyDb>();
};

impl StudyDb {
    /// Opens the database file at `path`, creating it and its parent directories if missing,
    /// and migrating its schema up to [`SCHEMA_VERSION`].
    ///
    /// Fails with [`StudyError::UnsupportedSchema`] on a file written by a newer version.
    pub fn open(path: &Path) -> Result<Self, StudyError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| StudyError::CreateDir {
                dir: dir.to_owned(),
                source,
            })?;
        }
        let open_err = |source| StudyError::Open {
            path: path.to_owned(),
            source,
        };
        let conn = Connection::open(path).map_err(open_err)?;
        conn.busy_timeout(BUSY_TIMEOUT).map_err(open_err)?;
        // The journal mode is a property of the file; reading it back also makes SQLite read
        // the header, so a file that is not a database is reported here, as an open error.
        let journal: String = conn
            .pragma_update_and_check(None, "journal_mode", "WAL", |row| row.get(0))
            .map_err(open_err)?;
        if !journal.eq_ignore_ascii_case("wal") {
            tracing::warn!(
                path = %path.display(),
                journal,
                "the study database cannot use write-ahead logging; commits stay durable but \
                 readers wait for writers"
            );
        }
        Self::setup(conn, Some(path.to_owned()))
    }

    /// Opens a new, empty database that lives in memory and vanishes when dropped (for tests).
    pub fn open_in_memory() -> Result<Self, StudyError> {
        let conn = Connection::open_in_memory().map_err(|source| StudyError::Open {
            path: PathBuf::from(":memory:"),
            source,
        })?;
        Self::setup(conn, None)
    }

    /// The database file, or `None` for an in-memory database.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Sets the connection's pragmas and migrates the schema.
    fn setup(mut conn: Connection, path: Option<PathBuf>) -> Result<Self, StudyError> {
        let location = location(path.as_deref());
        let sqlite = |action: &'static str| {
            let location = location.clone();
            move |source| StudyError::Sqlite {
                location,
                action,
                source,
            }
        };
        // Durability: once `record` has committed, the trial is in the write-ahead log, in the
        // operating system's hands, so a crash or SIGKILL of this process cannot lose it; with
        // `synchronous=NORMAL` that would already hold. `FULL` also syncs the log on every
        // commit, so the trial survives a power cut or a kernel crash too: one fsync per
        // finished episode, which costs nothing noticeable at the rate episodes end.
        conn.pragma_update(None, "synchronous", "FULL")
            .map_err(sqlite("set synchronous=FULL"))?;
        conn.pragma_update(None, "foreign_keys", "ON")
            .map_err(sqlite("enable foreign keys"))?;

        // The version is read and migrated in one write transaction, so two processes opening
        // a new file at once do not both create the schema.
        let tx = conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(sqlite("begin the schema migration"))?;
        let found: i32 = tx
            .pragma_query_value(None, "user_version", |row| row.get(0))
            .map_err(sqlite("read the schema version"))?;
        if !(0..=SCHEMA_VERSION).contains(&found) {
            return Err(StudyError::UnsupportedSchema {
                path: path.unwrap_or_else(|| PathBuf::from(":memory:")),
                found,
                supported: SCHEMA_VERSION,
            });
        }
        for (version, migration) in MIGRATIONS.iter().enumerate().skip(found as usize) {
            tx.execute_batch(migration)
                .map_err(sqlite("create or migrate the schema"))?;
            tracing::debug!(%location, version = version + 1, "study database schema migrated");
        }
        if found != SCHEMA_VERSION {
            tx.pragma_update(None, "user_version", SCHEMA_VERSION)
                .map_err(sqlite("write the schema version"))?;
        }
        tx.commit().map_err(sqlite("commit the schema migration"))?;
        Ok(Self {
            conn: Mutex::new(conn),
            path,
        })
    }

    /// Records a finished episode after checking it with [`NewTrial::validate`], in one
    /// transaction; returns the new trial's id. Once this returns `Ok`, the trial is stored.
    pub fn record(&self, t: &NewTrial) -> Result<i64, StudyError> {
        t.validate()?;
        let mut conn = self.lock();
        let tx = conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| self.sqlite("begin recording a trial", e))?;
        tx.prepare_cached(
            "INSERT INTO trials (session_id, operator, scenario, seed, controller,
                controller_kind, mode, distance_m, success, steps, sim_s, wall_s, inputs,
                end_reason, end_detail, started_at_ms, ended_at_ms, replay)
             VALUES (:session_id, :operator, :scenario, :seed, :controller,
                :controller_kind, :mode, :distance_m, :success, :steps, :sim_s, :wall_s, :inputs,
                :end_reason, :end_detail, :started_at_ms, :ended_at_ms, :replay)",
        )
        .and_then(|mut insert| {
            insert.execute(named_params! {
                ":session_id": t.session_id,
                ":operator": t.operator,
                ":scenario": t.scenario,
                ":seed": seed_to_sql(t.seed),
                ":controller": t.controller.name(),
                ":controller_kind": Sql(t.controller.kind()),
                ":mode": Sql(t.mode),
                ":distance_m": t.distance_m,
                ":success": t.success,
                ":steps": t.steps,
                ":sim_s": t.sim_s,
                ":wall_s": t.wall_s,
                ":inputs": t.inputs,
                ":end_reason": Sql(t.end_reason),
                ":end_detail": t.end_detail,
                ":started_at_ms": t.started_at_ms,
                ":ended_at_ms": t.ended_at_ms,
                ":replay": t.replay,
            })
        })
        .map_err(|e| self.sqlite("record a trial", e))?;
        let id = tx.last_insert_rowid();
        tx.commit()
            .map_err(|e| self.sqlite("commit a recorded trial", e))?;
        Ok(id)
    }

    /// The trials that match `f`, newest (most recently recorded) first.
    pub fn trials(&self, f: &TrialFilter) -> Result<Vec<Trial>, StudyError> {
        let conn = self.lock();
        let query = || -> rusqlite::Result<Vec<Trial>> {
            let mut select = conn.prepare_cached(
                "SELECT id, session_id, operator, scenario, seed, controller, mode, distance_m,
                    success, steps, sim_s, wall_s, inputs, end_reason, started_at_ms, ended_at_ms,
                    controller_kind, end_detail, replay
                 FROM trials
                 WHERE (:id IS NULL OR id = :id)
                   AND (:scenario IS NULL OR scenario = :scenario)
                   AND (:controller IS NULL OR controller = :controller)
                   AND (:controller_kind IS NULL OR controller_kind = :controller_kind)
                   AND (:operator IS NULL OR operator = :operator)
                   AND (:mode IS NULL OR mode = :mode)
                 ORDER BY id DESC
                 LIMIT :limit",
            )?;
            let rows = select.query_map(
                named_params! {
                    ":id": f.id,
                    ":scenario": f.scenario,
                    ":controller": f.controller,
                    ":controller_kind": f.controller_kind.map(Sql),
                    ":operator": f.operator,
                    ":mode": f.mode.map(Sql),
                    // A negative limit means no limit.
                    ":limit": f.limit.map_or(-1, i64::from),
                },
                trial_from_row,
            )?;
            rows.collect()
        };
        query().map_err(|e| self.sqlite("list trials", e))
    }

    /// Every scenario's results (sorted by name) over the trials of `mode` (all trials when
    /// `None`), each with its controllers best first: the highest success rate, then the
    /// longest mean distance, then by name.
    pub fn results(&self, mode: Option<Mode>) -> Result<Vec<ScenarioResults>, StudyError> {
        let conn = self.lock();
        let query = || -> rusqlite::Result<Vec<(String, ControllerResults)>> {
            let mut select = conn.prepare_cached(
                "SELECT scenario, controller, COUNT(*) AS trials, SUM(success) AS successes,
                    AVG(success) AS success_rate, MAX(distance_m), AVG(distance_m) AS mean_distance,
                    AVG(sim_s), controller_kind
                 FROM trials
                 WHERE (:mode IS NULL OR mode = :mode)
                 GROUP BY scenario, controller_kind, controller
                 ORDER BY scenario, success_rate DESC, mean_distance DESC, controller,
                    controller_kind",
            )?;
            let rows = select.query_map(named_params! {":mode": mode.map(Sql)}, |row| {
                Ok((
                    row.get(0)?,
                    ControllerResults {
                        controller: controller_from(row, 8, 1)?,
                        trials: row.get(2)?,
                        successes: row.get(3)?,
                        success_rate: row.get(4)?,
                        best_distance_m: row.get(5)?,
                        mean_distance_m: row.get(6)?,
                        mean_sim_s: row.get(7)?,
                    },
                ))
            })?;
            rows.collect()
        };
        let rows = query().map_err(|e| self.sqlite("aggregate the results", e))?;
        let mut results: Vec<ScenarioResults> = Vec::new();
        for (scenario, controller) in rows {
            match results.last_mut() {
                Some(last) if last.scenario == scenario => last.controllers.push(controller),
                _ => results.push(ScenarioResults {
                    scenario,
                    controllers: vec![controller],
                }),
            }
        }
        Ok(results)
    }

    /// The connection. A thread that panicked while holding the lock cannot have left a
    /// transaction half done (an unfinished transaction rolls back when dropped), so a
    /// poisoned lock is taken over.
    fn lock(&self) -> MutexGuard<'_, Connection> {
        self.conn.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn sqlite(&self, action: &'static str, source: rusqlite::Error) -> StudyError {
        StudyError::Sqlite {
            location: location(self.path.as_deref()),
            action,
            source,
        }
    }
}

/// How a database is named in error messages.
fn location(path: Option<&Path>) -> String {
    path.map_or_else(|| ":memory:".to_owned(), |p| p.display().to_string())
}

/// SQLite integers are signed 64-bit: a seed is stored as the `i64` with the same bits, so
/// every `u64` round-trips (seeds above `i64::MAX` read as negative numbers in raw SQL).
fn seed_to_sql(seed: u64) -> i64 {
    seed as i64
}

fn seed_from_sql(seed: i64) -> u64 {
    seed as u64
}

/// The controller stored in the kind column `kind` and the name column `name` of `row`.
fn controller_from(row: &Row<'_>, kind: usize, name: usize) -> rusqlite::Result<Controller> {
    let Sql(kind) = row.get::<_, Sql<ControllerKind>>(kind)?;
    Ok(Controller::from_parts(kind, &row.get::<_, String>(name)?))
}

fn trial_from_row(row: &Row<'_>) -> rusqlite::Result<Trial> {
    Ok(Trial {
        id: row.get(0)?,
        data: NewTrial {
            session_id: row.get(1)?,
            operator: row.get(2)?,
            scenario: row.get(3)?,
            seed: seed_from_sql(row.get(4)?),
            controller: controller_from(row, 16, 5)?,
            mode: row.get::<_, Sql<Mode>>(6)?.0,
            distance_m: row.get(7)?,
            success: row.get(8)?,
            steps: row.get(9)?,
            sim_s: row.get(10)?,
            wall_s: row.get(11)?,
            inputs: row.get(12)?,
            end_reason: row.get::<_, Sql<EndReason>>(13)?.0,
            end_detail: row.get(17)?,
            started_at_ms: row.get(14)?,
            ended_at_ms: row.get(15)?,
            replay: row.get(18)?,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::trial::tests::sample;
    use std::sync::Arc;
    use std::time::{SystemTime, UNIX_EPOCH};

    /// A directory of its own under the system's temporary directory, removed when dropped.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> Self {
            let nanos = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos());
            let dir = std::env::temp_dir().join(format!(
                "pirate-study-{name}-{}-{nanos}",
                std::process::id()
            ));
            std::fs::create_dir_all(&dir).unwrap();
            Self(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn trial(scenario: &str, controller: &str, operator: &str, mode: &str) -> NewTrial {
        NewTrial {
            scenario: scenario.to_owned(),
            controller: Controller::from_request(controller, false),
            operator: operator.to_owned(),
            mode: Mode::from_code(mode).unwrap(),
            ..sample()
        }
    }

    #[test]
    fn a_version_1_database_is_migrated_to_typed_controllers_and_end_reasons() {
        let dir = std::env::temp_dir().join(format!("pirate-db-v1-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("v1.sqlite");
        let _ = std::fs::remove_file(&path);
        {
            let conn = Connection::open(&path).unwrap();
            conn.execute_batch(MIGRATIONS[0]).unwrap();
            conn.pragma_update(None, "user_version", 1).unwrap();
            let old = [
                ("human", "StepLimit"),
                ("human-master:hrl-visual", "Success"),
                ("scripted", "Diverged(\"body w3 left the pipe\")"),
                ("srl-visual", "policy error: model srl-visual: bad shape"),
            ];
            for (controller, reason) in old {
                conn.execute(
                    "INSERT INTO trials (session_id, operator, scenario, seed, controller, mode,
                        distance_m, success, steps, sim_s, wall_s, inputs, end_reason,
                        started_at_ms, ended_at_ms)
                     VALUES ('s1', '', 'bend-1d', 0, ?1, 'free', 1.0, 0, 10, 0.5, 0.5, 0, ?2,
                        0, 1)",
                    rusqlite::params![controller, reason],
                )
                .unwrap();
            }
        }
        let db = StudyDb::open(&path).unwrap();
        let mut got: Vec<(Controller, EndReason, Option<String>)> = db
            .trials(&TrialFilter::default())
            .unwrap()
            .into_iter()
            .map(|t| (t.data.controller, t.data.end_reason, t.data.end_detail))
            .collect();
        got.reverse();
        let agent = |a: &str| Controller::Agent { agent: a.into() };
        assert_eq!(
            got,
            vec![
                (Controller::Human, EndReason::StepLimit, None),
                (
                    Controller::HumanMaster {
                        agent: "hrl-visual".into()
                    },
                    EndReason::Success,
                    None
                ),
                (
                    agent("scripted"),
                    EndReason::Diverged,
                    Some("body w3 left the pipe".into())
                ),
                (
                    agent("srl-visual"),
                    EndReason::PolicyError,
                    Some("model srl-visual: bad shape".into())
                ),
            ]
        );
        drop(db);
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn ids(db: &StudyDb, f: TrialFilter) -> Vec<i64> {
        db.trials(&f).unwrap().iter().map(|t| t.id).collect()
    }

    #[test]
    fn recorded_trials_read_back_newest_first() {
        let db = StudyDb::open_in_memory().unwrap();
        let first = NewTrial {
            seed: u64::MAX,
            success: true,
            started_at_ms: -5,
            ..sample()
        };
        let second = NewTrial {
            seed: 1 << 63,
            operator: "bob, \"the driver\"".to_owned(),
            distance_m: 0.0,
            ..sample()
        };
        let a = db.record(&first).unwrap();
        let b = db.record(&second).unwrap();
        assert!(b > a);
        let trials = db.trials(&TrialFilter::default()).unwrap();
        assert_eq!(
            trials,
            vec![
                Trial {
                    id: b,
                    data: second
                },
                Trial { id: a, data: first }
            ]
        );
    }

    #[test]
    fn each_filter_selects_its_trials() {
        let db = StudyDb::open_in_memory().unwrap();
        let rec = |t: NewTrial| db.record(&t).unwrap();
        let t1 = rec(trial("junction", "human", "alice", "study"));
        let t2 = rec(trial("junction", "scripted", "alice", "study"));
        let t3 = rec(trial("straight", "human", "bob", "free"));
        let t4 = rec(trial("straight", "naive-drive", "", "study"));
        let t5 = rec(trial("junction", "human", "bob", "free"));
        let some = |s: &str| Some(s.to_owned());

        assert_eq!(ids(&db, TrialFilter::default()), [t5, t4, t3, t2, t1]);
        let by_scenario = TrialFilter {
            scenario: some("straight"),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, by_scenario), [t4, t3]);
        let by_controller = TrialFilter {
            controller: some("human"),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, by_controller), [t5, t3, t1]);
        let by_operator = TrialFilter {
            operator: some("alice"),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, by_operator), [t2, t1]);
        let anonymous = TrialFilter {
            operator: some(""),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, anonymous), [t4]);
        let by_mode = TrialFilter {
            mode: Some(Mode::Free),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, by_mode), [t5, t3]);
        let limited = TrialFilter {
            limit: Some(2),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, limited), [t5, t4]);
        let none = TrialFilter {
            limit: Some(0),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, none), Vec::<i64>::new());
        let combined = TrialFilter {
            scenario: some("junction"),
            controller: some("human"),
            mode: Some(Mode::Study),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, combined), [t1]);
        let combined_limited = TrialFilter {
            controller: some("human"),
            operator: some("bob"),
            limit: Some(1),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, combined_limited), [t5]);
        let no_match = TrialFilter {
            scenario: some("junction' OR 1=1 --"),
            ..TrialFilter::default()
        };
        assert_eq!(ids(&db, no_match), Vec::<i64>::new());
    }

    #[test]
    fn an_invalid_trial_is_refused_naming_the_field_and_nothing_is_written() {
        let db = StudyDb::open_in_memory().unwrap();
        let bad = NewTrial {
            sim_s: f64::NAN,
            ..sample()
        };
        match db.record(&bad) {
            Err(StudyError::InvalidTrial(e)) => assert_eq!(e.field, "sim_s"),
            other => panic!("expected an invalid trial, got {other:?}"),
        }
        let message = db
            .record(&NewTrial {
                controller: Controller::Agent {
                    agent: String::new(),
                },
                ..sample()
            })
            .unwrap_err()
            .to_string();
        assert!(message.contains("`controller`"), "{message}");
        assert!(db.trials(&TrialFilter::default()).unwrap().is_empty());
    }

    /// Records `n` trials of `controller` on `scenario` with the given distances, successes
    /// and simulated times.
    fn record_runs(db: &StudyDb, scenario: &str, controller: &str, runs: &[(f64, bool, f64)]) {
        for &(distance_m, success, sim_s) in runs {
            db.record(&NewTrial {
                distance_m,
                success,
                sim_s,
                ..trial(scenario, controller, "alice", "study")
            })
            .unwrap();
        }
    }

    /// One controller's expected results: name, trials, successes, success rate, best
    /// distance, mean distance, mean simulated time.
    type Expected<'a> = (&'a str, u32, u32, f64, f64, f64, f64);

    /// Checks the scenarios and controllers come in the expected order, with the expected
    /// counts, and real numbers equal up to rounding.
    fn assert_results(actual: &[ScenarioResults], expected: &[(&str, &[Expected<'_>])]) {
        let shape = |r: &[ScenarioResults]| -> Vec<(String, Vec<String>)> {
            r.iter()
                .map(|s| {
                    (
                        s.scenario.clone(),
                        s.controllers
                            .iter()
                            .map(|c| c.controller.name().to_owned())
                            .collect(),
                    )
                })
                .collect()
        };
        let expected_shape: Vec<(String, Vec<String>)> = expected
            .iter()
            .map(|(s, cs)| (s.to_string(), cs.iter().map(|c| c.0.to_string()).collect()))
            .collect();
        assert_eq!(shape(actual), expected_shape);
        for (s, (_, cs)) in actual.iter().zip(expected) {
            for (c, &(name, trials, successes, rate, best, mean, sim)) in
                s.controllers.iter().zip(cs.iter())
            {
                let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
                assert_eq!(
                    (c.trials, c.successes),
                    (trials, successes),
                    "{} {name}",
                    s.scenario
                );
                assert!(
                    close(c.success_rate, rate)
                        && close(c.best_distance_m, best)
                        && close(c.mean_distance_m, mean)
                        && close(c.mean_sim_s, sim),
                    "{} {name}: {c:?}",
                    s.scenario
                );
            }
        }
    }

    #[test]
    fn results_aggregate_each_scenario_and_controller() {
        let db = StudyDb::open_in_memory().unwrap();
        assert_eq!(db.results(None).unwrap(), Vec::new());
        record_runs(
            &db,
            "eval-5-junction",
            "human",
            &[(10.0, true, 30.0), (4.0, false, 40.0), (7.0, false, 50.0)],
        );
        record_runs(
            &db,
            "eval-5-junction",
            "naive-drive",
            &[(2.0, false, 60.0), (3.0, false, 60.0)],
        );
        record_runs(
            &db,
            "eval-5-junction",
            "scripted",
            &[(12.0, true, 20.0), (12.0, true, 22.0), (9.0, false, 30.0)],
        );
        record_runs(
            &db,
            "dynamic-5-junction",
            "human",
            &[(5.0, false, 10.0), (5.0, false, 20.0)],
        );
        record_runs(
            &db,
            "dynamic-5-junction",
            "scripted",
            &[
                (8.0, true, 1.0),
                (2.0, false, 2.0),
                (6.5, false, 3.0),
                (3.5, false, 4.0),
            ],
        );
        record_runs(
            &db,
            "dynamic-5-junction",
            "naive-drive",
            &[(6.0, false, 7.0)],
        );

        let results = db.results(None).unwrap();
        assert_results(
            &results,
            &[
                (
                    "dynamic-5-junction",
                    &[
                        ("scripted", 4, 1, 0.25, 8.0, 5.0, 2.5),
                        // Both never succeed: the longer mean distance comes first.
                        ("naive-drive", 1, 0, 0.0, 6.0, 6.0, 7.0),
                        ("human", 2, 0, 0.0, 5.0, 5.0, 15.0),
                    ],
                ),
                (
                    "eval-5-junction",
                    &[
                        ("scripted", 3, 2, 2.0 / 3.0, 12.0, 11.0, 24.0),
                        ("human", 3, 1, 1.0 / 3.0, 10.0, 7.0, 40.0),
                        ("naive-drive", 2, 0, 0.0, 3.0, 2.5, 60.0),
                    ],
                ),
            ],
        );
        let csv = crate::study::results_csv(&results);
        assert_eq!(csv.lines().count(), 7);
        assert!(
            csv.contains("\r\neval-5-junction,agent,scripted,3,2,0.667,12.000,11.000,24.000\r\n"),
            "{csv}"
        );
    }

    #[test]
    fn results_of_one_mode_count_only_its_trials() {
        let db = StudyDb::open_in_memory().unwrap();
        let rec = |controller: &str, mode: &str, distance_m: f64| {
            db.record(&NewTrial {
                distance_m,
                ..trial("s", controller, "alice", mode)
            })
            .unwrap();
        };
        rec("human", "study", 1.0);
        rec("human", "free", 3.0);
        rec("human", "free", 5.0);
        rec("scripted", "free", 2.0);
        let counts = |mode: Option<Mode>| -> Vec<(String, u32, f64)> {
            db.results(mode).unwrap()[0]
                .controllers
                .iter()
                .map(|c| (c.controller.name().to_owned(), c.trials, c.mean_distance_m))
                .collect()
        };
        assert_eq!(counts(Some(Mode::Study)), [("human".to_owned(), 1, 1.0)]);
        assert_eq!(
            counts(Some(Mode::Free)),
            [
                ("human".to_owned(), 2, 4.0),
                ("scripted".to_owned(), 1, 2.0)
            ]
        );
        assert_eq!(
            counts(None),
            [
                ("human".to_owned(), 3, 3.0),
                ("scripted".to_owned(), 1, 2.0)
            ]
        );
    }

    #[test]
    fn an_aborted_trial_reads_back_as_aborted() {
        let db = StudyDb::open_in_memory().unwrap();
        let aborted = NewTrial {
            end_reason: EndReason::Aborted,
            ..sample()
        };
        let id = db.record(&aborted).unwrap();
        let back = db.trials(&TrialFilter::default()).unwrap();
        assert_eq!(back, vec![Trial { id, data: aborted }]);
    }

    #[test]
    fn results_break_ties_by_controller_name() {
        let db = StudyDb::open_in_memory().unwrap();
        record_runs(&db, "s", "b", &[(1.0, true, 1.0)]);
        record_runs(&db, "s", "a", &[(1.0, true, 1.0)]);
        let results = db.results(None).unwrap();
        let names: Vec<&str> = results[0]
            .controllers
            .iter()
            .map(|c| c.controller.name())
            .collect();
        assert_eq!(names, ["a", "b"]);
    }

    #[test]
    fn a_file_database_keeps_its_trials_when_reopened() {
        let tmp = TempDir::new("reopen");
        let path = tmp.0.join("nested").join("dir").join("study.sqlite");
        let first = sample();
        let second = NewTrial {
            controller: Controller::Agent {
                agent: "scripted".to_owned(),
            },
            success: true,
            ..sample()
        };
        let (a, b) = {
            let db = StudyDb::open(&path).unwrap();
            assert_eq!(db.path(), Some(path.as_path()));
            let a = db.record(&first).unwrap();
            let b = db.record(&second).unwrap();
            // Committed means in the file: another connection sees the trials at once.
            let other = Connection::open(&path).unwrap();
            let count: i64 = other
                .query_row("SELECT COUNT(*) FROM trials", [], |r| r.get(0))
                .unwrap();
            assert_eq!(count, 2);
            (a, b)
        };
        let db = StudyDb::open(&path).unwrap();
        assert_eq!(
            db.trials(&TrialFilter::default()).unwrap(),
            vec![
                Trial {
                    id: b,
                    data: second
                },
                Trial {
                    id: a,
                    data: first.clone()
                }
            ]
        );
        let c = db.record(&first).unwrap();
        assert!(c > b);
        drop(db);

        let raw = Connection::open(&path).unwrap();
        let journal: String = raw
            .pragma_query_value(None, "journal_mode", |r| r.get(0))
            .unwrap();
        assert_eq!(journal, "wal");
        let version: i32 = raw
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .unwrap();
        assert_eq!(version, SCHEMA_VERSION);
    }

    #[test]
    fn a_file_with_a_newer_schema_version_is_refused() {
        let tmp = TempDir::new("too-new");
        let path = tmp.0.join("study.sqlite");
        drop(StudyDb::open(&path).unwrap());
        Connection::open(&path)
            .unwrap()
            .pragma_update(None, "user_version", SCHEMA_VERSION + 1)
            .unwrap();
        match StudyDb::open(&path) {
            Err(e @ StudyError::UnsupportedSchema { .. }) => {
                let StudyError::UnsupportedSchema {
                    path: p,
                    found,
                    supported,
                } = &e
                else {
                    unreachable!()
                };
                assert_eq!(
                    (p.as_path(), *found, *supported),
                    (path.as_path(), SCHEMA_VERSION + 1, SCHEMA_VERSION)
                );
                let message = e.to_string();
                assert!(message.contains(&path.display().to_string()), "{message}");
                assert!(
                    message.contains(&format!("schema version {}", SCHEMA_VERSION + 1)),
                    "{message}"
                );
            }
            other => panic!("expected the file to be refused, got {other:?}"),
        }
    }

    #[test]
    fn a_file_that_is_not_a_database_is_refused_with_its_path() {
        let tmp = TempDir::new("not-a-db");
        let path = tmp.0.join("notes.sqlite");
        std::fs::write(
            &path,
            "these are not the trials you are looking for\n".repeat(100),
        )
        .unwrap();
        let err = StudyDb::open(&path).unwrap_err();
        assert!(matches!(err, StudyError::Open { .. }), "{err:?}");
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
    }

    #[test]
    fn a_file_with_a_foreign_trials_table_is_refused() {
        let tmp = TempDir::new("foreign");
        let path = tmp.0.join("other.sqlite");
        Connection::open(&path)
            .unwrap()
            .execute_batch("CREATE TABLE trials (x TEXT);")
            .unwrap();
        let err = StudyDb::open(&path).unwrap_err();
        assert!(matches!(err, StudyError::Sqlite { .. }), "{err:?}");
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
    }

    #[test]
    fn threads_record_through_one_shared_database() {
        let db = Arc::new(StudyDb::open_in_memory().unwrap());
        let threads: Vec<_> = (0..4)
            .map(|thread| {
                let db = Arc::clone(&db);
                std::thread::spawn(move || {
                    (0..50)
                        .map(|i| {
                            let t = NewTrial {
                                seed: thread * 1000 + i,
                                ..sample()
                            };
                            db.record(&t).unwrap()
                        })
                        .collect::<Vec<i64>>()
                })
            })
            .collect();
        let mut ids: Vec<i64> = threads
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), 200);
        let trials = db.trials(&TrialFilter::default()).unwrap();
        assert_eq!(trials.len(), 200);
        let mut seeds: Vec<u64> = trials.iter().map(|t| t.data.seed).collect();
        seeds.sort_unstable();
        let expected: Vec<u64> = (0..4)
            .flat_map(|t| (0..50).map(move |i| t * 1000 + i))
            .collect();
        assert_eq!(seeds, expected);
    }
}
