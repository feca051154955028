#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod designs;
pub mod error;
pub mod estimation;
pub mod formats;
pub mod model;
pub mod output;
pub mod sensing;
pub mod simulation;

pub use error::Error;
