//! What one frame of one sensor shows: the marker detector ([`detect`]: threshold → quads →
//! decode → refine → reconcile), a square marker's pose from its corners ([`pose`]: IPPE + LM)
//! and the ArTuga in a LiDAR point cloud ([`lidar`]).

pub mod detect;
pub mod lidar;
pub mod pose;
