//! The human-vs-agent study's database: every finished episode of every session is recorded
//! as a *trial* (who drove which controller on which scenario and seed, how far it got, how
//! long it took), kept in a SQLite file, listed with filters, and aggregated into per-scenario
//! results that can be exported as CSV.
//!
//! - [`NewTrial`], [`Trial`], [`TrialFilter`]: what a trial is, the checks it must pass to be
//!   stored, and how trials are selected;
//! - [`StudyDb`]: the file, its schema versions, recording and querying;
//! - [`ScenarioResults`], [`results_csv`]: the aggregated results, and their CSV export;
//! - [`trials_csv`]: the trials themselves as CSV, one row per trial.

mod db;
mod results;
mod trial;
mod trials_csv;

pub use db::{StudyDb, StudyError, SCHEMA_VERSION};
pub use results::{results_csv, ControllerResults, ScenarioResults, RESULTS_CSV_HEADER};
pub use trial::{InvalidTrial, NewTrial, Trial, TrialFilter};
pub use trials_csv::{trials_csv, TRIALS_CSV_HEADER};
