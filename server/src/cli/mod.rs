//! The command-line interface: one subcommand per module.

pub mod bench;
pub mod eval;
pub mod loadtest;
pub mod machine;
pub mod output;
pub mod scenario;
pub mod serve;
pub mod signal;
pub mod table;
#[cfg(feature = "train")]
pub mod train;

use clap::{Parser, Subcommand};

/// Autonomous in-pipe inspection robots: simulate, evaluate and serve the PIRATE robot.
#[derive(Parser, Debug)]
#[command(name = "pirate", version, about)]
pub struct Cli {
    /// What to do (default: `serve` with its defaults).
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands of `pirate`.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// List and inspect the pipe-network scenarios.
    #[command(subcommand)]
    Scenario(scenario::ScenarioCommand),
    /// Measure single-thread physics, environment and depth-camera throughput.
    Bench(bench::BenchArgs),
    /// Run an agent on a scenario for seeded episodes; report distance and success rate.
    Eval(eval::EvalArgs),
    /// Serve the API, the WebSocket sessions, the study database and the browser UI.
    Serve(serve::ServeArgs),
    /// Benchmark the server: N agent sessions with M viewers each on loopback.
    Loadtest(loadtest::LoadTestArgs),
    /// The comparison table: agents on the evaluation pipe and unseen networks, with noise,
    /// and the study's human trials.
    Table(table::TableArgs),
    /// Train with PPO (SRL, a skill, a master over frozen skills, or HRL SIMUL); plot curves.
    #[cfg(feature = "train")]
    Train(train::TrainArgs),
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Scenario(cmd)) => scenario::run(cmd),
        Some(Command::Bench(args)) => bench::run(args),
        Some(Command::Eval(args)) => eval::run(args),
        Some(Command::Serve(args)) => serve::run(args),
        Some(Command::Loadtest(args)) => loadtest::run(args),
        #[cfg(feature = "train")]
        Some(Command::Train(args)) => train::run(args),
        Some(Command::Table(args)) => table::run(args),
        None => serve::run(serve::ServeArgs::default()),
    }
}
