//! Reading and writing the data files users bring and take away (not the fabrication files,
//! which [`crate::output`] writes): images (8- and 16-bit, radiometric, palette-coloured),
//! point clouds (PCD, PLY, CSV), camera files (OpenCV and ROS YAML) and the YAML they share,
//! and recorded flights (`log`: ROS 2 MCAP and ROS 1 bags).

pub mod camera_file;
pub mod cloud;
pub mod image;
pub mod log;
pub mod palette;
pub mod radiometric;
pub mod yaml;
