//! The seam between designs and files: what a design produces ([`Artifact`]s: drawings, pages,
//! meshes, tables) and the one function that turns them into [`OutputFile`]s.

/// Why a format list was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FormatError {
    /// A format the design cannot be written in.
    #[error("format: '{item}' is not a format of this design; allowed: {allowed}")]
    Unknown {
        /// The format as given (lower case).
        item: String,
        /// The design's formats, comma-separated.
        allowed: String,
    },
    /// An empty list.
    #[error("format: no format given; allowed: {allowed}")]
    None {
        /// The design's formats, comma-separated.
        allowed: String,
    },
}

/// A list of formats, written `"svg,pdf"` or `["svg", "pdf"]` in a template.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum FormatList {
    /// Comma-separated.
    Text(String),
    /// A TOML array.
    List(Vec<String>),
}

/// A list as given on a command line (`--format svg,pdf`).
impl From<String> for FormatList {
    fn from(text: String) -> FormatList {
        FormatList::Text(text)
    }
}

impl FormatList {
    /// The formats, checked against `allowed`, in the order given, without repeats.
    pub fn resolve(&self, allowed: &[&str]) -> Result<Vec<String>, FormatError> {
        let items: Vec<String> = match self {
            FormatList::Text(t) => t
                .split(',')
                .map(|s| s.trim().to_ascii_lowercase())
                .collect(),
            FormatList::List(l) => l.iter().map(|s| s.trim().to_ascii_lowercase()).collect(),
        };
        let mut out: Vec<String> = Vec::new();
        for item in items.into_iter().filter(|s| !s.is_empty()) {
            if !allowed.contains(&item.as_str()) {
                return Err(FormatError::Unknown {
                    item,
                    allowed: allowed.join(", "),
                });
            }
            if !out.contains(&item) {
                out.push(item);
            }
        }
        if out.is_empty() {
            return Err(FormatError::None {
                allowed: allowed.join(", "),
            });
        }
        Ok(out)
    }
}
