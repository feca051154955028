//! The vocabulary every other part shares, depending on nothing above it: units and lengths,
//! plane geometry, dictionaries, the marker, the camera (lens model and poses), image types,
//! the [`target::Target`] a sensor sees, the LiDAR sensor models ([`lidar`], [`lidar_sensors`]),
//! and the heat physics of the stack.

pub mod camera;
pub mod dictionary;
pub mod geometry;
pub mod heat;
pub mod image;
pub mod lidar;
pub mod lidar_sensors;
pub mod marker;
pub mod target;
pub mod transform;
pub mod units;
