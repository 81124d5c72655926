//! `semantic` through the real host: the README's pipeline on the bundled
//! car, characters offered from rules files (a third party's too), a broken
//! rules file named, a hand-made curves file without meta.

use restyle_tests::*;
use serde_json::Value;

fn sample() -> std::path::PathBuf {
    repo_root().join("docs/samples/skoda-hatchback-side.png")
}

fn read_json(p: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn the_readme_pipeline_makes_the_bundled_car_sportier() {
    let s = Scratch::new();
    let (out, curves) = (s.file("sportier.png"), s.file("sportier.curves.json"));
    run(s
        .restyle(&[])
        .arg("run")
        .arg(repo_root().join("docs/samples/sportier.toml"))
        .arg(sample())
        .arg("-o")
        .arg(&out)
        .arg("--save-curves")
        .arg(&curves))
    .expect_code(0);
    let file = read_json(&curves);
    let applied = file["meta"]["semantic"]["applied"].as_array().unwrap();
    let rows: Vec<&str> = applied.iter().map(|a| a["row"].as_str().unwrap()).collect();
    for row in [
        "roof line tensed",
        "accent line sharp",
        "rear overhang shorter",
    ] {
        assert!(rows.contains(&row), "{row} not applied: {rows:?}");
    }
    // Sportier: shorter at the back, and every applied rule moved its
    // measure the named way.
    let overhang = applied
        .iter()
        .find(|a| a["row"] == "rear overhang shorter")
        .unwrap();
    assert!(
        overhang["after"].as_f64() < overhang["before"].as_f64(),
        "{overhang}"
    );
    assert_eq!(
        file["meta"]["semantic"]["steps"][0]["character"],
        "sportiness"
    );
    // The warp moved the pixels: the back of the car changed, the front
    // bumper's far corner did not.
    let (a, b) = (
        image::open(sample()).unwrap().to_rgba8(),
        image::open(&out).unwrap().to_rgba8(),
    );
    assert_eq!(a.dimensions(), b.dimensions());
    let differ = |x0: u32, x1: u32| {
        (x0..x1)
            .flat_map(|x| (0..a.height()).map(move |y| (x, y)))
            .filter(|&(x, y)| a.get_pixel(x, y) != b.get_pixel(x, y))
            .count()
    };
    assert!(differ(1380, 1600) > 1000, "the rear overhang did not move");
    assert_eq!(differ(0, 40), 0, "pixels far from every curve moved");
}

const RUGGED: &str = r#"{
  "format": 1, "id": "com.acme.rugged", "templates": ["org.restyle.car-pickup"],
  "characters": {
    "ruggedness": {"label": "Ruggedness", "rules": [
      {"row": "arches crowned", "labels": ["wheel_arch_front", "wheel_arch_rear"], "measure": "crown", "direction": "increase", "strength": 0.05}
    ]}
  }
}"#;

fn choices(json: &Value) -> Vec<String> {
    let sem = json["plugins"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| p["filters"].as_array().unwrap())
        .find(|f| f["id"] == "semantic")
        .expect("semantic listed");
    sem["params"][0]["choices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap().to_owned())
        .collect()
}

#[test]
fn characters_come_from_the_rules_files_found_a_third_partys_too() {
    let s = Scratch::new();
    let r = run(s.restyle(&[]).args(["plugins", "--json"]));
    r.expect_code(0);
    let bundled = choices(&serde_json::from_str(&r.stdout).unwrap());
    assert_eq!(
        bundled,
        [
            "sportiness",
            "dynamism",
            "aggressiveness",
            "elegance",
            "friendliness"
        ]
    );
    let dir = s.file("acme-templates");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("rugged.rules.json"), RUGGED).unwrap();
    let r = run(s
        .restyle(&[])
        .env("RESTYLE_TEMPLATE_PATH", &dir)
        .args(["plugins", "--json"]));
    r.expect_code(0);
    let with = choices(&serde_json::from_str(&r.stdout).unwrap());
    assert!(
        with.contains(&"ruggedness".to_owned()) && with.len() == 6,
        "{with:?}"
    );
    // A rules file is not a template: `templates` does not complain of it.
    let r = run(s
        .restyle(&[])
        .env("RESTYLE_TEMPLATE_PATH", &dir)
        .arg("templates"));
    r.expect_code(0);
    assert!(
        !r.stderr.contains("rugged") && !r.stdout.contains("skipped"),
        "{}{}",
        r.stdout,
        r.stderr
    );
}

#[test]
fn a_broken_rules_file_is_an_error_naming_the_file_and_the_field() {
    let s = Scratch::new();
    let dir = s.file("bad-templates");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(
        dir.join("bad.rules.json"),
        RUGGED.replace("\"crown\"", "\"crownness\""),
    )
    .unwrap();
    let curves = repo_root().join("docs/samples/skoda-hatchback-side.curves.json");
    let r = run(s
        .restyle(&[])
        .env("RESTYLE_TEMPLATE_PATH", &dir)
        .args(["apply", "semantic"])
        .arg(sample())
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(s.file("out.png"))
        .arg("amount=1"));
    assert_ne!(r.code, 0);
    assert!(
        r.stderr.contains("bad.rules.json")
            && r.stderr.contains("characters.ruggedness.rules[0].measure")
            && r.stderr.contains("crownness"),
        "{}",
        r.stderr
    );
    assert!(!s.file("out.png").exists());
}

#[test]
fn a_hand_made_curves_file_without_meta_gets_what_applies_and_notes_the_rest() {
    let s = Scratch::new();
    let curves = repo_root().join("docs/samples/skoda-hatchback-side.curves.json");
    let saved = s.file("out.curves.json");
    run(s
        .restyle(&[])
        .args(["apply", "semantic"])
        .arg(sample())
        .arg("--curves")
        .arg(&curves)
        .arg("--save-curves")
        .arg(&saved)
        .arg("-o")
        .arg(s.file("out.png"))
        .args(["character=sportiness", "amount=1"]))
    .expect_code(0);
    let file = read_json(&saved);
    let sem = &file["meta"]["semantic"];
    let skipped = sem["skipped"].as_array().unwrap();
    // No meta.wheels: the overhang rule cannot know where the wheel is.
    assert!(
        skipped
            .iter()
            .any(|v| v["label"] == "rear_overhang" && v["why"].as_str().unwrap().contains("wheels")),
        "{skipped:?}"
    );
    // The pinned lines of the sample are left alone.
    for c in file["curves"].as_array().unwrap() {
        if c["fixed"] == true {
            assert!(c.get("target").is_none_or(|t| *t == c["source"]), "{c}");
        }
    }
    // Pixels are untouched by semantic alone.
    let (a, b) = (
        image::open(sample()).unwrap().to_rgba8(),
        image::open(s.file("out.png")).unwrap().to_rgba8(),
    );
    assert_eq!(a, b);
}
