//! The bundled learned agents hold the README's results on the evaluation pipe: HRL VISUAL
//! drives the whole of `eval-5-junction` without noise and with sensor noise ×1 and ×3 (its
//! success rate on unseen networks is a `[[expect]]` entry of `dynamic-5-junction`).

use pirate_policies::eval::evaluate_with_noise;
use pirate_sim::scenario::{self, seeds};
use pirate_sim::sensors::NoiseConfig;

#[test]
fn hrl_visual_finishes_the_evaluation_pipe_with_and_without_sensor_noise() {
    let pipe = scenario::find("eval-5-junction").unwrap();
    let seed = seeds::EVALUATION.start;
    for level in [0.0, 1.0, 3.0] {
        let report = evaluate_with_noise(
            &pipe,
            "hrl-visual",
            1,
            seed,
            1,
            NoiseConfig::scaled(level),
            |_| {},
        )
        .unwrap();
        let e = &report.episodes[0];
        assert!(
            e.success,
            "noise ×{level}, seed {seed}: stopped at {:.2} m ({})",
            e.distance_m,
            e.reason_text()
        );
    }
}
