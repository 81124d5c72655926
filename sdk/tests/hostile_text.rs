//! Bounded fuzzing of the sdk's text parsers (curves files, templates) with
//! [`restyle_sdk::mutate`]: every broken file must parse to `Ok` or a clean
//! `Err`, never a panic. `RESTYLE_FUZZ_CASES=100000 cargo test
//! -p restyle-sdk --test hostile_text --release` is the longer run.

use std::path::Path;

use restyle_sdk::mutate::fuzz;
use restyle_sdk::{CurvesFile, Template};

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn broken_curves_files_never_panic() {
    let seeds = vec![
        std::fs::read_to_string(repo().join("docs/samples/skoda-hatchback-side.curves.json"))
            .unwrap(),
    ];
    assert!(CurvesFile::from_json(&seeds[0]).is_ok());
    fuzz("curves", &seeds, |t| {
        if let Ok(f) = CurvesFile::from_json(t) {
            // What a host does next with a file that parsed.
            let _ = restyle_sdk::curves::check_limits(&f.curves, 1600, 632);
            let _ = f.to_json();
        }
    });
}

#[test]
fn broken_templates_never_panic() {
    let seeds: Vec<String> = ["car-side.json", "car-pickup.json", "gas-cylinder.json"]
        .iter()
        .map(|n| std::fs::read_to_string(repo().join("templates").join(n)).unwrap())
        .collect();
    for s in &seeds {
        assert!(Template::from_json(s, "seed").is_ok());
    }
    fuzz("template", &seeds, |t| {
        let _ = Template::from_json(t, "fuzz");
    });
}
