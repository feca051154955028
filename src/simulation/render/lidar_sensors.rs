//! The catalogue of real LiDARs for `render lidar --sensor NAME`: it lives in
//! [`crate::model::lidar_sensors`], shared with the detector (`lidar detect --sensor NAME`);
//! re-exported here under the simulator's path.

pub use crate::model::lidar_sensors::{NAMES, NAMES_LINE, sensor};
