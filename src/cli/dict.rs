//! `artuga dict list | show | generate`.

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
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
}

pub fn run(command: DictCommand) -> Result<(), Error> {
    use artuga::model::dictionary;
    match command {
        DictCommand::List { json } => {
            let all = dictionary::builtin_all();
            if json {
                let rows: Vec<_> = all
                    .iter()
                    .map(|d| {
                        serde_json::json!({"name": d.name(), "bits": d.bits(), "codes": d.len(),
                            "min_distance": d.min_distance(), "correctable_bits": d.correctable_bits()})
                    })
                    .collect();
                println!("{}", serde_json::to_string_pretty(&rows).expect("JSON"));
            } else {
                println!(
                    "{:<18} {:>4} {:>6} {:>13} {:>12}",
                    "name", "bits", "codes", "min_distance", "correctable"
                );
                for d in all {
                    println!(
                        "{:<18} {:>4} {:>6} {:>13} {:>12}",
                        d.name(),
                        d.bits(),
                        d.len(),
                        d.min_distance(),
                        d.correctable_bits()
                    );
                }
            }
        }
        DictCommand::Show { dict, id, json } => {
            let d = artuga::model::dictionary::resolve(&dict)?;
            let bits = d.bits();
            match id {
                Some(id) => {
                    let code = d.code(id).ok_or_else(|| {
                        Error::invalid(
                            "id",
                            format!(
                                "{id} is not in dictionary {}; allowed 0..={}",
                                d.name(),
                                d.len() - 1
                            ),
                        )
                    })?;
                    let rows: Vec<String> = (0..bits)
                        .map(|r| {
                            (0..bits)
                                .map(|c| if code.cell(bits, r, c) { '1' } else { '0' })
                                .collect()
                        })
                        .collect();
                    if json {
                        let v = serde_json::json!({"dictionary": d.name(), "id": id, "bits": bits, "rows": rows});
                        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
                    } else {
                        println!(
                            "{} id {}: {}x{} bits, row-major from the top-left, 1 = white (border not shown)",
                            d.name(),
                            id,
                            bits,
                            bits
                        );
                        for row in rows {
                            let spaced: Vec<String> = row.chars().map(String::from).collect();
                            println!("{}", spaced.join(" "));
                        }
                    }
                }
                None => {
                    let codes: Vec<String> =
                        d.codes().iter().map(|c| c.to_bit_string(bits)).collect();
                    if json {
                        let v = serde_json::json!({"name": d.name(), "bits": bits, "min_distance": d.min_distance(), "codes": codes});
                        println!("{}", serde_json::to_string(&v).expect("JSON"));
                    } else {
                        println!(
                            "# {}: {} codes of {}x{} bits, minimum distance {}",
                            d.name(),
                            d.len(),
                            bits,
                            bits,
                            d.min_distance()
                        );
                        for (i, c) in codes.iter().enumerate() {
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
            if out.exists() && !force {
                return Err(Error::invalid(
                    "out",
                    format!(
                        "{} already exists; pass --force to overwrite",
                        out.display()
                    ),
                ));
            }
            let name = name.unwrap_or_else(|| {
                out.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "generated".into())
            });
            let config = dictionary::generate::GenerateConfig::new(&name, bits, count, seed);
            let d = dictionary::generate::generate(&config)?;
            let source = format!(
                "artuga {} dict generate --bits {bits} --count {count} --seed {seed}",
                env!("CARGO_PKG_VERSION")
            );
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
