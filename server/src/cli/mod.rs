//! The command-line interface: one subcommand per module.

pub mod bench;
pub mod eval;
pub mod scenario;

use clap::{Parser, Subcommand};

/// Autonomous in-pipe inspection robots: simulate, evaluate and serve the PIRATE robot.
#[derive(Parser, Debug)]
#[command(name = "pirate", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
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
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Scenario(cmd) => scenario::run(cmd),
        Command::Bench(args) => bench::run(args),
        Command::Eval(args) => eval::run(args),
    }
}
