//! `artuga make`: a design's parameters (template, then flags) → files in the output folder.
//!
//! Each design's parameter struct is both its template's serde type and its flags
//! (`clap::Args`, derived in the library under the `cli` feature). [`Flags`] parses those flags
//! without defaults, so that only the flags given on the command line are laid over the
//! template's values (or the serde defaults, without a template).

use artuga::designs::array::ArraySpec;
use artuga::designs::artuga::ArtugaParams;
use artuga::designs::board::make::BoardParams;
use artuga::designs::marker::MarkerParams;
use artuga::designs::sheet::SheetParams;
use artuga::designs::template::{self as config, DesignKind};
use artuga::designs::{self as make, Design, Made};
use artuga::error::Error;
use clap::parser::ValueSource;
use clap::{ArgMatches, Args, Command, FromArgMatches, Subcommand};
use serde::Serialize;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// `artuga make [DESIGN] [--config FILE] [--out DIR] [--force]`.
#[derive(Debug, Args)]
pub struct MakeArgs {
    /// The design; without one, the template given by --config, or the default kit.
    #[command(subcommand)]
    pub design: Option<MakeDesign>,
    /// A TOML template whose keys are this command's flags (flags given override it).
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<String>,
    /// Output folder (default: out/ for the kit, out/<design-name>/ for one design).
    #[arg(long, global = true, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into the folder whatever it holds (without it, only an earlier make of the same
    /// design there, known from its manifest.json, is replaced).
    #[arg(long, global = true)]
    pub force: bool,
}

/// The designs `make` writes.
#[derive(Debug, Subcommand)]
pub enum MakeDesign {
    /// One printed marker (SVG, PDF, PNG).
    Marker(Flags<MarkerParams>),
    /// Several markers on 1:1 pages with cut guides.
    Sheet(Flags<SheetParams>),
    /// The ArTuga fabrication kit: aluminium, cork and tape cut files, models, DRC, BOM.
    Artuga(ArtugaMake),
    /// The calibration boards (asymmetric circles, checkerboard, AprilGrid): print files,
    /// board.json/yaml, Kalibr target, heated multimodal kit.
    Board(Flags<BoardParams>),
    /// The spatial marker array: pose table, body and plate models, film cut files, visibility.
    Array(Flags<ArraySpec>),
}

/// `artuga make artuga`: the kit's parameters, and whether to add its design envelope.
#[derive(Debug, Args)]
pub struct ArtugaMake {
    /// The kit's parameters.
    #[command(flatten)]
    pub params: Flags<ArtugaParams>,
    /// Also simulate the kit's design envelope (as `artuga envelope`, the paper's sensors,
    /// 0.5 to 12 m, day, dark and glare, error budget on) and add its short table to the
    /// kit's PDF and envelope.json beside it. Off by default: make stays fast.
    #[arg(long)]
    pub envelope: bool,
    /// Samples per altitude and lighting of --envelope [default: 5, small so that make stays
    /// quick: 5 samples x 24 altitudes x 3 lightings = 360 simulated views].
    #[arg(long)]
    pub envelope_samples: Option<usize>,
}

/// The flags of a design whose parameters are `T`: `T`'s arguments with every default and
/// `required` taken off, so that the matches hold only the flags given on the command line.
/// The help still shows each default, taken from the serialised `T::default()`.
pub struct Flags<T> {
    matches: ArgMatches,
    params: PhantomData<fn() -> T>,
}

impl<T> std::fmt::Debug for Flags<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Flags")
            .field("matches", &self.matches)
            .finish()
    }
}

impl<T: Args + Serialize + Default> Args for Flags<T> {
    fn augment_args(cmd: Command) -> Command {
        let defaults = serde_json::to_value(T::default()).expect("parameters serialise");
        let before: Vec<clap::Id> = cmd.get_arguments().map(|a| a.get_id().clone()).collect();
        T::augment_args(cmd).mut_args(|arg| {
            if before.contains(arg.get_id()) {
                return arg;
            }
            // Keys are the flags' names in kebab-case; switches (`--strict`) show no default.
            let key = arg.get_id().as_str().replace('_', "-");
            let shown = match defaults.get(&key) {
                Some(value) if arg.get_action().takes_values() => default_text(value),
                _ => None,
            };
            let mut arg = arg.default_value(None).required(false);
            if let Some(text) = shown {
                if let Some(help) = arg.get_help().map(|h| format!("{h} [default: {text}]")) {
                    arg = arg.help(help);
                }
                if let Some(long) = arg
                    .get_long_help()
                    .map(|h| format!("{h} [default: {text}]"))
                {
                    arg = arg.long_help(long);
                }
            }
            arg
        })
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

impl<T> FromArgMatches for Flags<T> {
    fn from_arg_matches(matches: &ArgMatches) -> Result<Self, clap::Error> {
        Ok(Flags {
            matches: matches.clone(),
            params: PhantomData,
        })
    }

    fn update_from_arg_matches(&mut self, matches: &ArgMatches) -> Result<(), clap::Error> {
        self.matches = matches.clone();
        Ok(())
    }
}

impl<T: Args + FromArgMatches> Flags<T> {
    /// Lays the flags given on the command line over `params`: clap's derived update assigns a
    /// field only when its id is in the matches, which (defaults stripped) means given. A
    /// switch still has the implied value `false` when absent (clap adds it when it builds the
    /// command); that value is dropped, so a switch can only turn its setting on.
    fn apply(&self, params: &mut T) {
        let mut given = self.matches.clone();
        for arg in T::augment_args(Command::new("flags")).get_arguments() {
            let id = arg.get_id().as_str();
            if given.value_source(id) == Some(ValueSource::DefaultValue) {
                given
                    .try_remove_one::<bool>(id)
                    .expect("the only implied values are those of switches");
            }
        }
        params
            .update_from_arg_matches(&given)
            .expect("the flags clap parsed fit the struct they were derived from");
    }
}

/// A default as the help shows it: strings bare, numbers as Rust prints them (`300`, `0.04`).
fn default_text(value: &serde_json::Value) -> Option<String> {
    match value {
        serde_json::Value::Null => None,
        serde_json::Value::String(s) => Some(s.clone()),
        serde_json::Value::Number(n) => Some(match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.to_string(),
            (_, Some(i), _) => i.to_string(),
            (_, _, Some(f)) => f.to_string(),
            _ => n.to_string(),
        }),
        serde_json::Value::Array(items) => Some(
            items
                .iter()
                .filter_map(default_text)
                .collect::<Vec<_>>()
                .join(","),
        ),
        other => Some(other.to_string()),
    }
}

/// Reads the template, if any, checking that it describes `expected` (when given).
fn template(
    args: &MakeArgs,
    expected: Option<DesignKind>,
) -> Result<Option<(String, String, DesignKind)>, Error> {
    let Some(path) = &args.config else {
        return Ok(None);
    };
    let text = config::read(path)?;
    let kind = config::design_of(path, &text)?;
    if let Some(expected) = expected
        && expected != kind
    {
        return Err(Error::invalid(
            "config",
            format!(
                "{path} describes a {kind:?} design (key 'design'); use it with the matching make command or plain 'artuga make --config'"
            ),
        ));
    }
    Ok(Some((path.clone(), text, kind)))
}

/// A design's parameters: the template's values (else the serde defaults), then the flags
/// given.
fn parameters<T: Design + Args + FromArgMatches>(
    args: &MakeArgs,
    flags: Option<&Flags<T>>,
) -> Result<T, Error> {
    let mut params: T = match template(args, Some(T::KIND))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => T::default(),
    };
    if let Some(flags) = flags {
        flags.apply(&mut params);
    }
    Ok(params)
}

/// A design's parameters ([`parameters`]), and its files with their default folder.
fn build<T: Design + Args + FromArgMatches>(
    args: &MakeArgs,
    flags: Option<&Flags<T>>,
) -> Result<(Made, PathBuf), Error> {
    let params = parameters(args, flags)?;
    let made = params.make()?;
    let dir = PathBuf::from("out").join(params.folder(&made));
    Ok((made, dir))
}

/// `make artuga --envelope`: the kit's envelope simulated, its short table added to the kit's
/// PDF and `envelope.json` beside it.
fn add_envelope(args: &MakeArgs, a: &ArtugaMake, made: &mut Made) -> Result<(), super::Failure> {
    use artuga::simulation::experiment::envelope::{self as env, EnvelopeConfig, EnvelopeDesign};
    let params = parameters(args, Some(&a.params))?;
    let config = EnvelopeConfig {
        design: EnvelopeDesign::Kit(params),
        samples: a.envelope_samples.unwrap_or(5),
        ..EnvelopeConfig::default()
    };
    let result = env::envelope(&config, &super::envelope::progress("envelope"))?;
    let lines = env::summary_lines(&result);
    if !artuga::designs::artuga::artifacts::append_pdf_pages(
        &mut made.artifacts,
        "design envelope",
        &lines,
    ) {
        return Err(Error::invalid(
            "envelope",
            "the envelope's table goes into the kit's PDF; allowed: a --format that includes pdf",
        )
        .into());
    }
    made.artifacts.push(
        artuga::output::artifact::Artifact::new(
            "envelope.json",
            artuga::output::artifact::Content::json(&result),
            artuga::output::FileRole::Report,
        )
        .units("m"),
    );
    Ok(())
}

pub fn run(args: MakeArgs) -> Result<(), super::Failure> {
    let (mut made, default_dir) = match &args.design {
        Some(MakeDesign::Marker(flags)) => build(&args, Some(flags))?,
        Some(MakeDesign::Sheet(flags)) => build(&args, Some(flags))?,
        Some(MakeDesign::Artuga(a)) => build(&args, Some(&a.params))?,
        Some(MakeDesign::Board(flags)) => build(&args, Some(flags))?,
        Some(MakeDesign::Array(flags)) => build(&args, Some(flags))?,
        None => match template(&args, None)?.map(|t| t.2) {
            Some(DesignKind::Marker) => build::<MarkerParams>(&args, None)?,
            Some(DesignKind::Sheet) => build::<SheetParams>(&args, None)?,
            Some(DesignKind::Artuga) => build::<ArtugaParams>(&args, None)?,
            Some(DesignKind::Board) => build::<BoardParams>(&args, None)?,
            Some(DesignKind::Array) => build::<ArraySpec>(&args, None)?,
            Some(DesignKind::Kit) | None => (make::default_kit::make()?, PathBuf::from("out")),
        },
    };
    let dir = args.out.clone().unwrap_or(default_dir);
    if let Some(MakeDesign::Artuga(a)) = &args.design
        && a.envelope_samples.is_some()
        && !a.envelope
    {
        return Err(Error::invalid(
            "envelope-samples",
            "applies only with --envelope; allowed: make artuga --envelope --envelope-samples N",
        )
        .into());
    }
    if let Some(MakeDesign::Artuga(a)) = &args.design
        && a.envelope
    {
        // The folder is checked before the simulation runs, as it will be written.
        artuga::output::check_writable(&dir, &made.files()?, args.force).map_err(Error::from)?;
        add_envelope(&args, a, &mut made)?;
    }
    let files = made.files()?;
    artuga::output::write_all(&dir, &files, args.force)?;
    for line in make::artuga::make::summary(&made) {
        eprintln!("{line}");
    }
    println!("wrote {} files to {}", files.len(), dir.display());
    for f in &files {
        println!("  {}", Path::new(&f.path).display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::DeserializeOwned;

    fn flags<T: Args + Serialize + Default>(argv: &[&str]) -> Flags<T> {
        let cmd = Flags::<T>::augment_args(Command::new("make"));
        let matches = cmd
            .try_get_matches_from(std::iter::once("make").chain(argv.iter().copied()))
            .unwrap();
        Flags::from_arg_matches(&matches).unwrap()
    }

    fn template<T: DeserializeOwned>(text: &str) -> T {
        config::parse("t.toml", text).unwrap()
    }

    #[test]
    fn the_command_line_is_well_formed() {
        // clap's own consistency checks (they run in debug builds).
        use clap::CommandFactory;
        crate::cli::Cli::command().debug_assert();
    }

    #[test]
    fn only_the_flags_given_override_the_template() {
        let mut p: MarkerParams = template("id = 3\nsize = \"50mm\"\nformat = [\"svg\"]\n");
        flags::<MarkerParams>(&["--dpi", "150", "--format", "png,svg"]).apply(&mut p);
        assert_eq!((p.id, p.size.as_str(), p.dpi), (3, "50mm", 150.0));
        assert_eq!(
            p.format,
            artuga::output::artifact::FormatList::Text("png,svg".into())
        );
        assert_eq!(p.page, MarkerParams::default().page);
        let mut q: MarkerParams = template("id = 3\n");
        flags::<MarkerParams>(&[]).apply(&mut q);
        assert_eq!(q, template::<MarkerParams>("id = 3\n"));
    }

    #[test]
    fn a_switch_can_only_turn_its_setting_on() {
        // clap gives an absent switch the implied value false; it must not undo the template.
        let absent = flags::<ArtugaParams>(&["--id", "2"]);
        assert_eq!(
            absent.matches.value_source("strict"),
            Some(ValueSource::DefaultValue)
        );
        let mut p: ArtugaParams = template("strict = true\n");
        absent.apply(&mut p);
        assert!(p.strict);
        assert_eq!(p.id, 2);
        let mut p: ArtugaParams = template("strict = false\n");
        flags::<ArtugaParams>(&["--strict"]).apply(&mut p);
        assert!(p.strict);
        let mut p: BoardParams = template("rows = 10\nallow-even-rows = true\n");
        flags::<BoardParams>(&["--cols", "5"]).apply(&mut p);
        assert!(p.allow_even_rows);
        assert_eq!((p.cols, p.rows), (5, 10));
    }

    #[test]
    fn an_option_is_set_only_when_given() {
        let mut p: BoardParams = template("kerf-cork = \"0.2mm\"\n");
        flags::<BoardParams>(&["--kerf-aluminium", "0.1mm"]).apply(&mut p);
        assert_eq!(p.kerf_cork.as_deref(), Some("0.2mm"));
        assert_eq!(p.kerf_aluminium.as_deref(), Some("0.1mm"));
    }

    #[test]
    fn the_help_shows_the_serde_defaults() {
        let help = |mut cmd: Command| cmd.render_help().to_string();
        let marker = help(Flags::<MarkerParams>::augment_args(Command::new("marker")));
        assert!(marker.contains("[default: 220mm]"), "{marker}");
        assert!(marker.contains("[default: svg,pdf,png]"), "{marker}");
        assert!(marker.contains("[default: 300]"), "{marker}");
        let sheet = help(Flags::<SheetParams>::augment_args(Command::new("sheet")));
        assert!(sheet.contains("[default: 50mm]"), "{sheet}");
        let artuga = help(Flags::<ArtugaParams>::augment_args(Command::new("artuga")));
        assert!(artuga.contains("[default: 0.04]"), "{artuga}");
        assert!(!artuga.contains("[default: false]"), "{artuga}");
        let array = help(Flags::<ArraySpec>::augment_args(Command::new("array")));
        assert!(array.contains("[default: 500x500mm]") && !array.contains("--marker"));
    }
}
