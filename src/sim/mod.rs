//! Signal simulator: portable RNG, cam profiles, AR noise and torque traces (SPEC sections
//! 1, 2 and 5). Everything here is deterministic for a given seed on every platform.

pub mod cam;
pub mod error;
pub mod rng;

pub use cam::{CamPoint, CamProfile, Segment, ViaPoint};
pub use error::SimError;
pub use rng::{Rng, splitmix64};
