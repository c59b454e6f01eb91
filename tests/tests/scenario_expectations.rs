//! The scenario regression suite: every `[[expect]]` entry of every bundled scenario is run
//! through the evaluation runner and checked. A new scenario file with expectations is a new
//! case; every failure is listed, not just the first.

use pirate_policies::regression::check_all;
use pirate_sim::scenario;

#[test]
fn every_bundled_expectation_holds() {
    let all = scenario::bundled();
    let cases: usize = all.iter().map(|sc| sc.expect.len()).sum();
    assert!(cases > 0, "no bundled scenario has an [[expect]] entry");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let failures = check_all(&all, threads);
    assert!(
        failures.is_empty(),
        "{} of {cases} expectation(s) failed:\n  {}",
        failures.len(),
        failures.join("\n  ")
    );
}
