//! The seam between designs and files: designs return artifacts (`output::artifact`) and never
//! call an exporter themselves; `output::artifact::to_files` is the one place that does.

use std::path::Path;

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_design_calls_an_exporter() {
    let mut files = Vec::new();
    rust_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src/designs"),
        &mut files,
    );
    assert!(files.len() > 10, "{files:?}");
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            assert!(
                !line.contains("export::") && !line.contains("output::export"),
                "{}:{}: a design calls an exporter; return an Artifact instead: {line}",
                file.display(),
                n + 1
            );
        }
    }
}
