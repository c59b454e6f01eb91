//! The observation layout: the one place that says what every slot of an observation holds.
//!
//! `docs/observation.md` mirrors these tables; a test fails when the two differ.

use crate::robot::layout::{NUM_ACTUATORS, NUM_JOINTS, NUM_MODULES, NUM_WHEELS};

/// One named block of consecutive observation values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    /// Block name as written in the document.
    pub name: &'static str,
    /// Number of values.
    pub len: usize,
    /// Unit and meaning, one line.
    pub meaning: &'static str,
}

/// The frame the kinematic state set gives link and wheel poses in: the first layout
/// (world coordinates, the paper's) or the transferable one (the robot's own frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// World coordinates ([`KINEMATIC`]): the layout of every model trained before the robot
    /// frame, and the default.
    #[default]
    World,
    /// The front module M1's own frame, with the gravity direction and M1's velocity in it
    /// ([`KINEMATIC_ROBOT`]): the same values whichever way the pipe runs, so what a policy
    /// learns at one bend holds at the next.
    Robot,
}

impl Frame {
    /// The frame's name as configs and cards spell it (`world`, `robot`).
    pub fn name(self) -> &'static str {
        match self {
            Frame::World => "world",
            Frame::Robot => "robot",
        }
    }
}

/// The kinematic state set in world coordinates ([`Frame::World`]), in order.
pub const KINEMATIC: [Block; 7] = [
    Block {
        name: "joint_position",
        len: NUM_JOINTS,
        meaning: "J1..J6 angle (rad); positive J1, J2, J4, J5 close a V",
    },
    Block {
        name: "joint_velocity",
        len: NUM_JOINTS,
        meaning: "J1..J6 speed (rad/s)",
    },
    Block {
        name: "link_orientation",
        len: 4 * NUM_MODULES,
        meaning: "M1..M6 world orientation quaternion (x, y, z, w) each",
    },
    Block {
        name: "link_position",
        len: 3 * NUM_MODULES,
        meaning: "M1..M6 world position (m), x, y, z each",
    },
    Block {
        name: "wheel_position",
        len: 3 * NUM_WHEELS,
        meaning: "w1..w6 world position (m), x, y, z each",
    },
    Block {
        name: "wheel_velocity",
        len: NUM_WHEELS,
        meaning: "w1..w6 spin speed (rad/s), positive drives forward",
    },
    Block {
        name: "previous_action",
        len: NUM_ACTUATORS,
        meaning: "the last action applied, w1..w6, J1..J6, in [-1, 1]",
    },
];

/// The kinematic state set in the robot's own frame ([`Frame::Robot`]), in order. Poses are
/// relative to M1's body axes (x forward along the robot), so M1's own pose is left out:
/// every value varies.
pub const KINEMATIC_ROBOT: [Block; 9] = [
    KINEMATIC[0],
    KINEMATIC[1],
    Block {
        name: "gravity",
        len: 3,
        meaning: "unit gravity direction in M1's frame",
    },
    Block {
        name: "front_velocity",
        len: 3,
        meaning: "M1's linear velocity in its own frame (m/s)",
    },
    Block {
        name: "link_orientation",
        len: 4 * (NUM_MODULES - 1),
        meaning: "M2..M6 orientation relative to M1, quaternion (x, y, z, w) each",
    },
    Block {
        name: "link_position",
        len: 3 * (NUM_MODULES - 1),
        meaning: "M2..M6 position in M1's frame (m), x, y, z each",
    },
    Block {
        name: "wheel_position",
        len: 3 * NUM_WHEELS,
        meaning: "w1..w6 position in M1's frame (m), x, y, z each",
    },
    KINEMATIC[5],
    KINEMATIC[6],
];

/// Total length of a table of blocks.
const fn blocks_len(blocks: &[Block]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < blocks.len() {
        n += blocks[i].len;
        i += 1;
    }
    n
}

/// Length of the kinematic state set in world coordinates.
pub const KINEMATIC_LEN: usize = blocks_len(&KINEMATIC);

/// Length of the kinematic state set in the robot's frame.
pub const KINEMATIC_ROBOT_LEN: usize = blocks_len(&KINEMATIC_ROBOT);

/// The kinematic blocks in `frame`.
pub fn kinematic_blocks(frame: Frame) -> &'static [Block] {
    match frame {
        Frame::World => &KINEMATIC,
        Frame::Robot => &KINEMATIC_ROBOT,
    }
}

/// Length of the kinematic state set in `frame`.
pub fn kinematic_len(frame: Frame) -> usize {
    match frame {
        Frame::World => KINEMATIC_LEN,
        Frame::Robot => KINEMATIC_ROBOT_LEN,
    }
}

/// Name of the depth block that the visual state set appends (width × height values,
/// row-major, row 0 on top, normalised to [0, 1]).
pub const DEPTH_BLOCK: &str = "depth_image";

/// Which observation the environment returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateSet {
    /// Joint, link and wheel kinematics plus the previous action.
    #[default]
    Kinematic,
    /// The kinematic set followed by the depth image.
    Visual,
}

/// Observation length for a state set in `frame` with a `pixels`-value depth image.
pub fn observation_len(set: StateSet, frame: Frame, pixels: usize) -> usize {
    match set {
        StateSet::Kinematic => kinematic_len(frame),
        StateSet::Visual => kinematic_len(frame) + pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Heading of the robot-frame table in docs/observation.md.
    const ROBOT_HEADING: &str = "## Kinematic state set, robot frame";

    /// Parses the table rows `| name | len | meaning |` of `text`.
    fn documented(text: &str) -> Vec<(String, String)> {
        text.lines()
            .filter(|l| l.starts_with("| `"))
            .map(|l| {
                let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
                (cells[0].trim_matches('`').to_string(), cells[1].to_string())
            })
            .collect()
    }

    fn rows(blocks: &[Block]) -> Vec<(String, String)> {
        blocks
            .iter()
            .map(|b| (b.name.to_string(), b.len.to_string()))
            .collect()
    }

    #[test]
    fn document_matches_code() {
        let text = include_str!("../../../docs/observation.md");
        let (world, robot) = text.split_at(text.find(ROBOT_HEADING).expect("robot-frame table"));
        let mut code = rows(&KINEMATIC);
        code.push((DEPTH_BLOCK.to_string(), "W×H".to_string()));
        assert_eq!(
            documented(world),
            code,
            "docs/observation.md and env::layout disagree"
        );
        assert_eq!(
            documented(robot),
            rows(&KINEMATIC_ROBOT),
            "the robot-frame table of docs/observation.md and env::layout disagree"
        );
        assert!(world.contains(&format!("{KINEMATIC_LEN} values")));
        assert!(robot.contains(&format!("{KINEMATIC_ROBOT_LEN} values")));
    }
}
