//! Pipe networks: segments, the arclength-parameterised centerline and its projection.

pub mod index;
pub mod network;
pub mod segment;

pub use network::{NetworkError, PipeNetwork, Projection, DIAMETER_RANGE};
pub use segment::{direction_name, CenterlineFrame, PlacedSegment, SegmentShape, SegmentSpec};
