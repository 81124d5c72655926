//! `restyle-gui [IMAGE] [--curves FILE] [--pipeline FILE]`: the Restyle
//! window (also started as `restyle gui`).

use std::path::PathBuf;
use std::process::ExitCode;

use restyle_gui::app::{Options, RestyleApp};
use restyle_host::registry::Registry;

const USAGE: &str = "usage: restyle gui [IMAGE] [--curves FILE] [--pipeline FILE]";

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        settings: restyle_gui::settings::Settings::path(),
        ..Options::default()
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => return Err(String::new()),
            "--curves" | "--pipeline" => {
                let v = it
                    .next()
                    .ok_or_else(|| format!("{a} needs a file"))
                    .map(PathBuf::from)?;
                if a == "--curves" {
                    o.curves = Some(v);
                } else {
                    o.pipeline = Some(v);
                }
            }
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            s if o.image.is_none() => o.image = Some(PathBuf::from(s)),
            s => return Err(format!("one image at a time (also given: {s})")),
        }
    }
    // Files are checked now, so a typo is said on the terminal too.
    for p in [&o.image, &o.curves, &o.pipeline].into_iter().flatten() {
        if !p.is_file() {
            return Err(format!("{}: no such file", p.display()));
        }
    }
    Ok(o)
}

fn main() -> ExitCode {
    restyle_gui::STARTED.get_or_init(std::time::Instant::now);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = match parse(&args) {
        Ok(o) => o,
        Err(e) if e.is_empty() => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("restyle gui: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let size = options
        .settings
        .as_deref()
        .map(|p| restyle_gui::settings::Settings::load(p).0)
        .and_then(|s| s.window)
        .unwrap_or([1400.0, 900.0]);
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Restyle")
            .with_inner_size(size)
            .with_drag_and_drop(true),
        ..Default::default()
    };
    let r = eframe::run_native(
        "Restyle",
        native,
        Box::new(move |cc| {
            let mut registry = Registry::discover();
            // Filters run in worker processes of the `restyle` next to this
            // executable, so a crashing plugin cannot take the edit with it.
            let worker = std::env::current_exe().ok().and_then(|p| {
                let exe = p.with_file_name(format!("restyle{}", std::env::consts::EXE_SUFFIX));
                exe.is_file().then_some(exe)
            });
            match worker {
                Some(exe) => registry.isolate(Some(restyle_host::worker::Isolation {
                    exe,
                    max_memory: restyle_host::worker::default_max_memory(),
                })),
                None => eprintln!(
                    "restyle gui: warning: no `restyle` next to this executable: filters run \
                     in the window's own process"
                ),
            }
            Ok(Box::new(RestyleApp::new(&cc.egui_ctx, registry, options)))
        }),
    );
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("restyle gui: cannot open a window: {e}");
            ExitCode::FAILURE
        }
    }
}
