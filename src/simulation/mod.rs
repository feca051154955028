//! The synthetic world every design is proven in: the visual, thermal and LiDAR renderers with
//! their exact ground truth ([`render`]) and the papers' experiments run on them
//! ([`experiment`]).

pub mod experiment;
pub mod render;
