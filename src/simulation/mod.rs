//! The synthetic world every design is proven in: the visual, thermal and LiDAR renderers with
//! their exact ground truth ([`render`]) and the papers' experiments run on them
//! ([`experiment`]).

pub mod budget;
pub mod experiment;
pub mod render;

/// Why a simulation could not run: the library's error, or a camera or scene the renderers
/// refuse (`RenderError` sits above the crate's `Error`, so it is a variant here, not there).
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// Bad input, from the library.
    #[error(transparent)]
    Artuga(#[from] crate::error::Error),
    /// A renderer refused its camera or scene.
    #[error("{field}: {source}")]
    Render {
        /// What is at fault (`camera`, `scene`).
        field: &'static str,
        /// What is wrong.
        source: render::RenderError,
    },
}

impl SimulationError {
    /// `Render { field, source }`, for `map_err`.
    pub fn render(field: &'static str) -> impl Fn(render::RenderError) -> SimulationError + Copy {
        move |source| SimulationError::Render { field, source }
    }

    /// The process exit code: as the library's error's, 2 for a refused camera or scene.
    pub fn exit_code(&self) -> i32 {
        match self {
            SimulationError::Artuga(e) => e.exit_code(),
            SimulationError::Render { .. } => 2,
        }
    }
}

/// The library's errors a `?` meets directly in code returning [`SimulationError`].
macro_rules! from_library_errors {
    ($($t:ty),*) => {$(
        impl From<$t> for SimulationError {
            fn from(e: $t) -> SimulationError {
                SimulationError::Artuga(e.into())
            }
        }
    )*};
}
from_library_errors!(
    crate::output::OutputError,
    crate::formats::cloud::CloudFileError,
    crate::formats::cloud::CloudWriteError
);
