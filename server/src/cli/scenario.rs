//! `pirate scenario`: list the bundled scenarios and show one network.

use clap::Subcommand;

/// Scenario subcommands.
#[derive(Subcommand, Debug)]
pub enum ScenarioCommand {
    /// List the bundled scenarios.
    List,
}

/// Runs a scenario subcommand.
pub fn run(cmd: ScenarioCommand) -> anyhow::Result<()> {
    match cmd {
        ScenarioCommand::List => Ok(()),
    }
}
