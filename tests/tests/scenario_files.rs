//! Every bundled scenario file builds valid networks; every broken fixture fails with an
//! error naming the file and the field.

use pirate_policies::scripted::sensing::enters_climbing;
use pirate_sim::pipe::{PipeNetwork, SegmentShape};
use pirate_sim::scenario::{self, find_self_overlap, Scenario, ScenarioError, ROBOT_LENGTH_M};
use pirate_tests::repo;
use rapier3d::math::Vector;
use std::path::PathBuf;

const SEEDS: u64 = 50;

fn fixture(name: &str) -> PathBuf {
    repo().join("tests/fixtures/broken").join(name)
}

#[test]
fn every_bundled_scenario_builds_valid_networks_for_many_seeds() {
    let all = scenario::bundled();
    let names: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
    for want in [
        "straight-2m",
        "bend-1d",
        "bend-2d",
        "vertical-up",
        "static-3-junction",
        "dynamic-3-junction",
        "dynamic-5-junction",
        "eval-5-junction",
        "skill-clamp-drive",
        "skill-enter-turn",
        "skill-exit-turn",
    ] {
        assert!(
            names.contains(&want),
            "missing bundled scenario {want}: {names:?}"
        );
    }
    for sc in &all {
        assert!(!sc.description.is_empty());
        for seed in 0..SEEDS {
            let net = sc.network(seed);
            net.validate()
                .unwrap_or_else(|e| panic!("{} seed {seed}: {e}", sc.name));
            assert_eq!(
                find_self_overlap(&net),
                None,
                "{} seed {seed} overlaps",
                sc.name
            );
            sc.check_start(&net)
                .unwrap_or_else(|e| panic!("{} seed {seed}: start: {e}", sc.name));
            let s = sc.start_arclength(&net, seed);
            assert!(
                s >= ROBOT_LENGTH_M && s <= net.length(),
                "{} seed {seed}: {s}",
                sc.name
            );
        }
    }
}

#[test]
fn dynamic_scenarios_are_deterministic_per_seed_and_vary_across_seeds() {
    for sc in scenario::bundled().iter().filter(|s| s.is_dynamic()) {
        let nets: Vec<PipeNetwork> = (0..SEEDS).map(|seed| sc.network(seed)).collect();
        for (seed, net) in nets.iter().enumerate() {
            assert_eq!(
                *net,
                sc.network(seed as u64),
                "{} seed {seed} not reproducible",
                sc.name
            );
        }
        let unique = nets
            .iter()
            .enumerate()
            .filter(|(i, n)| !nets[..*i].contains(n))
            .count();
        assert!(
            unique > (SEEDS as usize) * 9 / 10,
            "{}: only {unique} distinct networks",
            sc.name
        );
    }
}

#[test]
fn static_scenarios_ignore_the_seed() {
    for sc in scenario::bundled().iter().filter(|s| !s.is_dynamic()) {
        assert_eq!(sc.network(0), sc.network(12345), "{}", sc.name);
    }
}

#[test]
fn the_long_lead_skill_networks_start_the_robot_on_straight_pipe_before_the_first_bend() {
    let short = scenario::find("skill-stretches").unwrap();
    let long = scenario::find("skill-stretches-long-lead").unwrap();
    let first_bend = |sc: &Scenario, seed| {
        let net = sc.network(seed);
        let start = sc.start_arclength(&net, seed);
        let (_, bend) = net.bends().next().expect("a bend");
        bend.s_start - start
    };
    for seed in 0..SEEDS {
        let room = first_bend(&long, seed);
        assert!(
            room > 0.05,
            "seed {seed}: the nose is {room} m before the bend"
        );
    }
    assert!(
        (0..SEEDS).any(|seed| first_bend(&short, seed) < 0.0),
        "the short lead-in starts some robots inside the first bend"
    );
}

#[test]
fn the_climbing_skill_networks_meet_their_second_bend_out_of_a_vertical_climb() {
    let sc = scenario::find("skill-stretches-climbing").unwrap();
    for seed in 0..SEEDS {
        let net = sc.network(seed);
        let climbing: Vec<bool> = net.bends().map(|(_, b)| enters_climbing(b)).collect();
        assert!(climbing.len() >= 2, "seed {seed}: {} bends", climbing.len());
        assert!(!climbing[0], "seed {seed}: the first bend starts level");
        assert!(
            climbing[1],
            "seed {seed}: the second bend is entered climbing"
        );
    }
}

#[test]
fn skill_scenarios_start_where_the_skill_begins() {
    let enter = scenario::find("skill-enter-turn").unwrap();
    let exit = scenario::find("skill-exit-turn").unwrap();
    let clamp = scenario::find("skill-clamp-drive").unwrap();
    for seed in 0..SEEDS {
        let net = enter.network(seed);
        let (_, bend) = net.bends().next().expect("one bend");
        assert!((enter.start_arclength(&net, seed) - (bend.s_start - 0.1)).abs() < 1e-5);

        let net = exit.network(seed);
        let (_, bend) = net.bends().next().expect("one bend");
        let mid = bend.s_start + 0.5 * bend.length();
        assert!((exit.start_arclength(&net, seed) - mid).abs() < 1e-5);

        let net = clamp.network(seed);
        assert_eq!(net.bends().count(), 0);
        assert!((1.5..=3.0).contains(&net.length()), "{}", net.length());
        assert!((0.080..=0.125).contains(&net.diameter));
    }
}

#[test]
fn eval_5_junction_climbs_and_runs_upside_down() {
    let sc = scenario::find("eval-5-junction").unwrap();
    let net = sc.network(0);
    let len = net.length();
    assert!((6.4..=6.8).contains(&len), "length {len}");
    assert_eq!(net.bends().count(), 5);
    let vertical = net.segments().iter().any(|seg| {
        matches!(seg.shape, SegmentShape::Straight { .. }) && seg.entry.tangent().z.abs() > 0.99
    });
    assert!(vertical, "no vertical section");
    let upside_down = net.segments().iter().any(|seg| {
        matches!(seg.shape, SegmentShape::Straight { .. })
            && (seg.entry.rotation * Vector::Z).z < -0.99
    });
    assert!(upside_down, "no upside-down stretch");
    assert_eq!(find_self_overlap(&net), None);
}

/// (fixture file, field the error must name, a word of the message).
const BROKEN: &[(&str, &str, &str)] = &[
    ("unknown-field.toml", "segments[0].colour", "unknown field"),
    ("unknown-top-level-field.toml", "colour", "unknown field"),
    ("wrong-type.toml", "segments[0].length", "invalid type"),
    ("missing-name.toml", "name", "missing"),
    (
        "diameter-out-of-range.toml",
        "diameter_mm",
        "between 80 and 125",
    ),
    (
        "radius-too-small.toml",
        "segments[1].radius_d",
        "0.5 must be between 1 and 4",
    ),
    ("bad-direction.toml", "segments[1].direction", "sideways"),
    ("empty-segments.toml", "segments", "empty"),
    ("bend-first.toml", "segments[0].type", "straight"),
    ("bend-last.toml", "segments[1].type", "straight"),
    ("start-beyond-end.toml", "start.offset_m", "beyond the end"),
    ("negative-spacing.toml", "generator.spacing_m", "positive"),
    (
        "bends-min-greater-than-max.toml",
        "generator.bends",
        "greater than max",
    ),
    (
        "spacing-min-greater-than-max.toml",
        "generator.spacing_m",
        "greater than max",
    ),
    (
        "start-bend-not-drawn.toml",
        "start.bend",
        "not in every network",
    ),
    (
        "expect-rate-out-of-range.toml",
        "expect[0].min_success_rate",
        "between 0 and 1",
    ),
    (
        "negative-max-steps.toml",
        "episode.max_steps",
        "invalid value",
    ),
    ("no-network.toml", "segments", "required"),
    ("missing-segment-type.toml", "segments[0].type", "missing"),
    ("self-overlap.toml", "segments", "overlaps itself"),
];

#[test]
fn broken_fixtures_fail_naming_file_and_field() {
    for &(file, field, word) in BROKEN {
        let path = fixture(file);
        let err = Scenario::load(&path).expect_err(file);
        let msg = err.to_string();
        assert!(
            msg.contains(file),
            "{file}: error does not name the file: {msg}"
        );
        assert_eq!(err.field_path(), Some(field), "{file}: {msg}");
        assert!(
            msg.contains(&format!(": {field}: ")),
            "{file}: error does not name the field {field}: {msg}"
        );
        assert!(msg.contains(word), "{file}: expected `{word}` in: {msg}");
        // Loading by path through `find` gives the same error.
        let via_find = scenario::find(path.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert_eq!(via_find, msg);
    }
}

#[test]
fn every_fixture_in_the_directory_is_covered() {
    let dir = fixture("");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10);
    for f in &files {
        assert!(
            BROKEN.iter().any(|(b, _, _)| b == f),
            "fixture {f} has no expectation"
        );
    }
}

#[test]
fn syntax_errors_report_a_position() {
    let err = Scenario::from_toml_str("bad.toml", "name = \"x\"\ndescription = [\n").unwrap_err();
    assert!(matches!(err, ScenarioError::Syntax { .. }), "{err}");
    assert!(err.to_string().starts_with("bad.toml: line "), "{err}");
}

#[test]
fn unknown_names_list_the_bundled_ones() {
    let msg = scenario::find("nope").unwrap_err().to_string();
    for name in scenario::bundled_names() {
        assert!(msg.contains(name), "{msg}");
    }
}

/// No bundled expectation runs a development or training seed: every `[[expect]]` entry is
/// judged on evaluation seeds, which nobody tunes on.
#[test]
fn every_bundled_expectation_runs_evaluation_seeds_only() {
    let eval = scenario::seeds::EVALUATION;
    for sc in scenario::bundled() {
        for e in &sc.expect {
            let seeds = e.seeds();
            assert!(
                eval.start <= seeds.start && seeds.end <= eval.end,
                "{} / {}: seeds {seeds:?} are not all evaluation seeds ({eval:?})",
                sc.name,
                e.agent
            );
        }
    }
}
