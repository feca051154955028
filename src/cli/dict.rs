//! `artuga dict list | show | generate`.

use super::inputs::print_json;
use artuga::error::Error;
use clap::Subcommand;
use std::path::PathBuf;

/// Dictionary commands.
#[derive(Debug, Subcommand)]
pub enum DictCommand {
    /// Every predefined dictionary with its bits, size and minimum distance.
    List {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The bit grid of one code, or every code of a dictionary.
    Show {
        /// Dictionary name or file path.
        dict: String,
        /// The id to show; without it, every code.
        id: Option<usize>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Generate a dictionary that maximises the minimum distance (rotations included).
    Generate {
        /// Marker side in bits (2..=8).
        #[arg(long)]
        bits: usize,
        /// Number of codes.
        #[arg(long)]
        count: usize,
        /// Seed of the random search.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// File to write (artuga's dictionary format).
        #[arg(long)]
        out: PathBuf,
        /// Name written in the file [default: the file's stem].
        #[arg(long)]
        name: Option<String>,
        /// Overwrite an existing file (without it, only a file this same command wrote is
        /// rewritten).
        #[arg(long)]
        force: bool,
    },
}

/// `artuga dict`.
pub fn run(command: DictCommand) -> Result<(), Error> {
    use artuga::model::dictionary;
    match command {
        DictCommand::List { json } => {
            let all: Vec<_> = dictionary::builtin_all()
                .iter()
                .map(|d| d.summary())
                .collect();
            if json {
                print_json(&all);
            } else {
                println!(
                    "{:<18} {:>4} {:>6} {:>13} {:>12}",
                    "name", "bits", "codes", "min_distance", "correctable"
                );
                for d in all {
                    println!(
                        "{:<18} {:>4} {:>6} {:>13} {:>12}",
                        d.name, d.bits, d.codes, d.min_distance, d.correctable_bits
                    );
                }
            }
        }
        DictCommand::Show { dict, id, json } => {
            let d = dictionary::resolve(&dict)?;
            match id {
                Some(id) => {
                    let grid = d.code_grid(id).ok_or_else(|| {
                        Error::invalid(
                            "id",
                            format!(
                                "{id} is not in dictionary {}; allowed 0..={}",
                                d.name(),
                                d.len() - 1
                            ),
                        )
                    })?;
                    if json {
                        print_json(&grid);
                    } else {
                        println!(
                            "{} id {}: {}x{} bits, row-major from the top-left, 1 = white (border not shown)",
                            grid.dictionary, id, grid.bits, grid.bits
                        );
                        for row in grid.rows {
                            let spaced: Vec<String> = row.chars().map(String::from).collect();
                            println!("{}", spaced.join(" "));
                        }
                    }
                }
                None => {
                    let list = d.code_list();
                    if json {
                        // One line: a dictionary of thousands of codes stays greppable.
                        let value = serde_json::to_value(&list).expect("JSON");
                        println!("{value}");
                    } else {
                        println!(
                            "# {}: {} codes of {}x{} bits, minimum distance {}",
                            list.name,
                            list.codes.len(),
                            list.bits,
                            list.bits,
                            list.min_distance
                        );
                        for (i, c) in list.codes.iter().enumerate() {
                            println!("{i:>5} {c}");
                        }
                    }
                }
            }
        }
        DictCommand::Generate {
            bits,
            count,
            seed,
            out,
            name,
            force,
        } => {
            let name = name.unwrap_or_else(|| {
                out.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "generated".into())
            });
            let source = format!(
                "artuga {} dict generate --bits {bits} --count {count} --seed {seed}",
                env!("CARGO_PKG_VERSION")
            );
            // Generation is deterministic: a file this same command wrote is rewritten as it
            // is. Any other file there (another dictionary: markers printed from it would no
            // longer read) is kept unless --force.
            if out.exists() && !force {
                let text = std::fs::read_to_string(&out).unwrap_or_default();
                let header: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
                let same = header.contains(&format!("# name: {name}").as_str())
                    && header.contains(&format!("# source: {source}").as_str());
                if !same {
                    return Err(Error::invalid(
                        "out",
                        format!(
                            "{} already exists and is not this command's dictionary (same name, bits, count and seed); choose another --out, or pass --force to overwrite",
                            out.display()
                        ),
                    ));
                }
            }
            let config = dictionary::generate::GenerateConfig::new(&name, bits, count, seed);
            let d = dictionary::generate::generate(&config)?;
            artuga::output::write_atomic(
                &out,
                dictionary::format::write_text(&d, &source).as_bytes(),
            )?;
            println!(
                "generated {} codes of {}x{} bits with minimum distance {} (rotations included) -> {}",
                d.len(),
                bits,
                bits,
                d.min_distance(),
                out.display()
            );
        }
    }
    Ok(())
}
