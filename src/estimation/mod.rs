//! What many detections say together: the circle board, the checkerboard ([`checker_detect`]),
//! the AprilGrid ([`aprilgrid_detect`]) and the ChArUco board ([`charuco_detect`]) in an image, and the camera's
//! intrinsics from many views ([`board_detect`], [`calibrate`]), the transforms between
//! sensors, the camera's pose in the spatial array ([`track`]) and the late fusion of the three
//! sensors ([`fusion`]) and over a recorded flight ([`flight`]).

pub mod aprilgrid_detect;
pub mod board_detect;
pub mod calibrate;
pub mod charuco_detect;
pub mod checker_detect;
pub mod flight;
pub mod fusion;
pub mod track;
