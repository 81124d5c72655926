//! The `restyle` command line: `plugins`, `templates`, `apply`, `run`, `batch`.
//!
//! Exit status: 0 on success, 1 when the work failed (a bad file, a failed
//! filter, any failed file of a batch), 2 for a malformed command line.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{ArgAction, CommandFactory, Parser, Subcommand};

use crate::error::{Error, Result};
use crate::help;
use crate::job::{BatchOptions, JobFiles, run_batch, run_job};
use crate::pipeline::{Plan, read_pipeline, single_step};
use crate::registry::Registry;
use crate::services::Services;
use crate::terminal::{Terminal, TerminalBatch, Verbosity};

/// Restyle: reshape product photos by their character lines.
#[derive(Parser, Debug)]
#[command(name = "restyle", version, about, long_about = None)]
struct Cli {
    /// More output (-v info, -vv debug).
    #[arg(short, long, action = ArgAction::Count, global = true)]
    verbose: u8,
    /// Only errors.
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the window (`restyle-gui`, next to this executable): edit the
    /// curves with a live preview, chain filters.
    Gui {
        /// Image to open.
        image: Option<PathBuf>,
        /// Curves file to load with it.
        #[arg(long)]
        curves: Option<PathBuf>,
        /// Pipeline file to load as the chain.
        #[arg(long)]
        pipeline: Option<PathBuf>,
    },
    /// List the filters of every plugin found, with their parameters.
    Plugins {
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// List the product templates found.
    Templates {
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Run one filter on one image. `restyle apply FILTER --help` lists its parameters.
    #[command(disable_help_flag = true)]
    Apply {
        /// Filter id (see `restyle plugins`).
        filter: Option<String>,
        /// Input image.
        input: Option<PathBuf>,
        /// Output image (PNG, JPEG, TIFF or WebP, by extension).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Curves file to load into the document.
        #[arg(long, value_name = "FILE")]
        curves: Option<PathBuf>,
        /// Write the document's curves here afterwards.
        #[arg(long, value_name = "FILE")]
        save_curves: Option<PathBuf>,
        /// Fail a file when no curves come out (detect found nothing).
        #[arg(long)]
        require_curves: bool,
        /// Run the filters in a worker process, so a crashing plugin cannot
        /// take this process down (batch does by default).
        #[arg(long)]
        isolate: bool,
        /// Memory limit of a worker process (4G, 512M; default: half the
        /// machine's memory).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
        /// Filter parameters as key=value.
        #[arg(value_name = "key=value")]
        params: Vec<String>,
        /// Print help (with FILTER: the filter's parameters).
        #[arg(short, long, action = ArgAction::SetTrue)]
        help: bool,
    },
    /// Run a pipeline file on one image.
    Run {
        /// Pipeline file (TOML, [[step]] tables).
        pipeline: PathBuf,
        /// Input image.
        input: PathBuf,
        /// Output image.
        #[arg(short, long)]
        output: PathBuf,
        /// Curves file to load into the document.
        #[arg(long, value_name = "FILE")]
        curves: Option<PathBuf>,
        /// Write the document's curves here afterwards.
        #[arg(long, value_name = "FILE")]
        save_curves: Option<PathBuf>,
        /// Fail a file when no curves come out (detect found nothing).
        #[arg(long)]
        require_curves: bool,
        /// A filter's declared input for every step that takes it, over the
        /// pipeline file's (`sketch=SKETCH.png`, `sketch_curves=S.json`).
        #[arg(long = "input", value_name = "ID=FILE")]
        inputs_given: Vec<String>,
        /// Run the filters in a worker process, so a crashing plugin cannot
        /// take this process down (batch does by default).
        #[arg(long)]
        isolate: bool,
        /// Memory limit of a worker process (4G, 512M; default: half the
        /// machine's memory).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
    },
    /// Run a pipeline over many images (files or folders) in parallel.
    Batch {
        /// Pipeline file.
        pipeline: PathBuf,
        /// Input images or folders of images.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output folder: results are written as OUTDIR/<input file name>.
        #[arg(short, long, value_name = "OUTDIR")]
        output: PathBuf,
        /// Load curves from DIR/<input stem>.curves.json for each input.
        #[arg(long, value_name = "DIR")]
        curves_dir: Option<PathBuf>,
        /// Count a file as failed when no curves come out (detect found nothing).
        #[arg(long)]
        require_curves: bool,

        /// Also write OUTDIR/<input stem>.curves.json for each result.
        #[arg(long)]
        save_curves: bool,
        /// Worker threads (default: one per core).
        #[arg(short, long, default_value_t = 0)]
        jobs: usize,
        /// A filter's declared input shared by every file (`sketch=SKETCH.png`),
        /// over the pipeline file's.
        #[arg(long = "input", value_name = "ID=FILE")]
        inputs_given: Vec<String>,
        /// Run the filters in this process instead of worker processes
        /// (faster to start; a crashing plugin then ends the whole batch).
        #[arg(long)]
        in_process: bool,
        /// Memory limit of each worker process (4G, 512M; default: half the
        /// machine's memory).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
    },
    /// Serve filter calls for a host process on stdin/stdout (internal).
    #[command(hide = true)]
    Worker {
        /// Address-space limit, bytes.
        #[arg(long)]
        max_memory: u64,
    },
}

fn verbosity(cli: &Cli) -> Verbosity {
    match (cli.quiet, cli.verbose) {
        (true, _) => Verbosity::Quiet,
        (false, 0) => Verbosity::Normal,
        (false, 1) => Verbosity::Verbose,
        _ => Verbosity::Debug,
    }
}

fn load_registry(v: Verbosity) -> Registry {
    let reg = Registry::discover();
    if v >= Verbosity::Normal {
        for w in reg.all_warnings() {
            eprintln!("restyle: warning: {w}");
        }
    }
    reg
}

fn run_single(
    plan: &Plan,
    reg: &Registry,
    files: JobFiles,
    v: Verbosity,
    cancel: &Arc<AtomicBool>,
) -> Result<()> {
    // A progress bar for the filter's own progress, only on a terminal.
    let bar = crate::terminal::bar(v, 1000, "{spinner} {bar:30} {percent:>3}% {msg}", 120);
    let make = |label: &str| {
        bar.set_position(0);
        bar.set_message(label.to_owned());
        Services::new(
            label,
            Arc::new(Terminal::new(v, cancel.clone()).with_bar(bar.clone())),
        )
    };
    let out = run_job(plan, reg, &files, &make);
    bar.finish_and_clear();
    let doc = out?;
    if v >= Verbosity::Verbose {
        eprintln!(
            "restyle: wrote {} ({}×{}, {} curves)",
            files.output.display(),
            doc.image.width(),
            doc.image.height(),
            doc.curves.len()
        );
    }
    Ok(())
}

fn dispatch(cli: Cli, cancel: &Arc<AtomicBool>) -> Result<i32> {
    let v = verbosity(&cli);
    match cli.command {
        Command::Worker { max_memory } => Ok(crate::worker::serve(max_memory, cancel.clone())),
        Command::Plugins { json } => {
            let reg = Registry::discover();
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&help::plugins_json(&reg)).expect("json")
                );
            } else {
                for w in reg.all_warnings() {
                    eprintln!("restyle: warning: {w}");
                }
                print!("{}", help::plugins_text(&reg));
            }
            Ok(0)
        }
        Command::Gui {
            image,
            curves,
            pipeline,
        } => start_gui(image, curves, pipeline),
        Command::Templates { json } => {
            let list = crate::templates::discover();
            if json {
                println!("{}", serde_json::to_string_pretty(&list).expect("json"));
            } else {
                for w in &list.warnings {
                    eprintln!("restyle: warning: {w}");
                }
                for t in &list.templates {
                    println!(
                        "{:<32} {:<8} {:<10} {}",
                        t.id,
                        t.version,
                        t.kind,
                        t.path.display()
                    );
                }
                if list.templates.is_empty() {
                    println!("no templates found");
                }
                let dirs: Vec<String> = list
                    .search_path
                    .iter()
                    .map(|d| d.display().to_string())
                    .collect();
                println!("searched: {}", dirs.join(", "));
            }
            Ok(0)
        }
        Command::Apply {
            filter,
            input,
            output,
            curves,
            save_curves,
            params,
            help,
            require_curves,
            isolate,
            max_memory,
        } => {
            let Some(filter) = filter else {
                let mut cmd = Cli::command();
                let apply = cmd.find_subcommand_mut("apply").expect("apply exists");
                apply.print_help().ok();
                return Ok(if help { 0 } else { 2 });
            };
            let mut reg = load_registry(if help { Verbosity::Quiet } else { v });
            isolate_if(&mut reg, isolate, max_memory.as_deref())?;
            if help {
                let (_, d) = reg.find(&filter)?;
                print!("{}", help::filter_help(d));
                return Ok(0);
            }
            let (Some(input), Some(output)) = (input, output) else {
                return Err(Error::Usage(format!(
                    "usage: restyle apply {filter} IN -o OUT [key=value ...] (see restyle apply {filter} --help)"
                )));
            };
            let mut plan = single_step(&reg, &filter, &params)?;
            plan.require_curves |= require_curves;
            plan.check_inputs(&reg)?;
            let files = JobFiles {
                input,
                output,
                curves,
                save_curves,
            };
            run_single(&plan, &reg, files, v, cancel)?;
            Ok(0)
        }
        Command::Run {
            pipeline,
            input,
            output,
            curves,
            save_curves,
            require_curves,
            inputs_given: given,
            isolate,
            max_memory,
        } => {
            let mut reg = load_registry(v);
            isolate_if(&mut reg, isolate, max_memory.as_deref())?;
            let mut plan = read_pipeline(&pipeline, &reg)?;
            plan.require_curves |= require_curves;
            give_inputs(&mut plan, &reg, &given)?;
            let files = JobFiles {
                input,
                output,
                curves,
                save_curves,
            };
            run_single(&plan, &reg, files, v, cancel)?;
            Ok(0)
        }
        Command::Batch {
            pipeline,
            inputs,
            output,
            curves_dir,
            save_curves,
            jobs,
            require_curves,
            inputs_given: given,
            in_process,
            max_memory,
        } => {
            let mut reg = load_registry(v);
            isolate_if(&mut reg, !in_process, max_memory.as_deref())?;
            let mut plan = read_pipeline(&pipeline, &reg)?;
            plan.require_curves |= require_curves;
            give_inputs(&mut plan, &reg, &given)?;
            let opts = BatchOptions {
                out_dir: output,
                curves_dir,
                save_curves,
                jobs,
                cancel: cancel.clone(),
            };
            let files = crate::job::expand_inputs(&inputs)?.len();
            let frontend = TerminalBatch::new(v, cancel.clone(), files);
            let report = run_batch(&plan, &reg, &inputs, &opts, &frontend);
            frontend.finish();
            let report = report?;
            let (failed, cancelled) = (&report.failed, &report.cancelled);
            if v > Verbosity::Quiet || !failed.is_empty() || !cancelled.is_empty() {
                let done = if report.found_nothing.is_empty() {
                    format!("{} done", report.done.len())
                } else {
                    format!(
                        "{} done: {} with curves, {} found nothing",
                        report.done.len(),
                        report.done.len() - report.found_nothing.len(),
                        report.found_nothing.len()
                    )
                };
                eprintln!(
                    "restyle: batch: {done}, {} failed{}",
                    failed.len(),
                    if cancelled.is_empty() {
                        String::new()
                    } else {
                        format!(", {} not written (cancelled)", cancelled.len())
                    }
                );
            }
            for (p, e) in failed {
                eprintln!("restyle:   {}: {e}", p.display());
            }
            Ok(if !cancelled.is_empty() {
                CANCELLED
            } else if failed.is_empty() {
                0
            } else {
                1
            })
        }
    }
}

/// Turn on worker processes (with their memory limit) when asked.
fn isolate_if(reg: &mut Registry, on: bool, max_memory: Option<&str>) -> Result<()> {
    let limit = match max_memory {
        Some(t) => {
            crate::worker::parse_size(t).map_err(|e| Error::Usage(format!("--max-memory {e}")))?
        }
        None => crate::worker::default_max_memory(),
    };
    if !on {
        if max_memory.is_some() {
            return Err(Error::Usage(
                "--max-memory limits worker processes: add --isolate (batch isolates by default)"
                    .into(),
            ));
        }
        return Ok(());
    }
    let iso = crate::worker::Isolation::this_executable(limit)
        .map_err(|e| Error::Usage(format!("cannot find this executable to start workers: {e}")))?;
    reg.isolate(Some(iso));
    Ok(())
}

/// `--input ID=FILE` arguments into the plan's steps, then the plan's
/// inputs checked: a missing required one is refused before any work.
fn give_inputs(plan: &mut Plan, reg: &Registry, given: &[String]) -> Result<()> {
    for g in given {
        let (k, p) = g.split_once('=').ok_or_else(|| {
            Error::Usage(format!(
                "--input {g}: expected ID=FILE (see restyle apply FILTER --help for a filter's inputs)"
            ))
        })?;
        plan.give_input(reg, k.trim(), std::path::Path::new(p))?;
    }
    plan.check_inputs(reg)
}

/// The window is its own executable, so the command line stays small and
/// starts fast; `restyle gui` runs it with the same arguments and waits.
fn start_gui(
    image: Option<PathBuf>,
    curves: Option<PathBuf>,
    pipeline: Option<PathBuf>,
) -> Result<i32> {
    let exe = std::env::current_exe()
        .ok()
        .and_then(|p| {
            p.parent()
                .map(|d| d.join(format!("restyle-gui{}", std::env::consts::EXE_SUFFIX)))
        })
        .filter(|p| p.is_file())
        .ok_or_else(|| {
            Error::Usage(
                "the window is not built next to this executable: run `cargo xtask gui`, or \
                 `cargo build --release -p restyle-gui`"
                    .to_owned(),
            )
        })?;
    let mut cmd = std::process::Command::new(&exe);
    cmd.args(image.iter().map(|p| p.as_os_str()));
    if let Some(c) = curves {
        cmd.arg("--curves").arg(c);
    }
    if let Some(p) = pipeline {
        cmd.arg("--pipeline").arg(p);
    }
    // On Unix the window takes this process's place, so signals and a
    // kill reach it directly; elsewhere run it and pass its status on.
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        let e = cmd.exec();
        Err(Error::io(&exe, e))
    }
    #[cfg(not(unix))]
    {
        let status = cmd.status().map_err(|e| Error::io(&exe, e))?;
        Ok(status.code().unwrap_or(1))
    }
}

/// Exit status after Ctrl-C (128 + SIGINT, as shells report it).
const CANCELLED: i32 = 130;

/// The first Ctrl-C asks the running filters to stop (they do between
/// stages, and nothing half-done is written); a second one quits at once.
fn stop_on_ctrl_c() -> Arc<AtomicBool> {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    // Without a handler (another one installed, no signals here) Ctrl-C
    // keeps its default: the process ends, and atomic writes still leave
    // no partial output.
    // With the `termination` feature the same handler takes SIGTERM and
    // SIGHUP. It never panics: stderr may be closed (eprintln! would).
    let _ = ctrlc::set_handler(move || {
        use std::io::Write;
        if flag.swap(true, Ordering::SeqCst) {
            crate::files::remove_live_temps();
            std::process::exit(CANCELLED);
        }
        let _ = writeln!(
            std::io::stderr(),
            "restyle: stopping after the current stage (Ctrl-C again to quit now)"
        );
    });
    cancel
}

/// Parse the process's arguments, run, and return the exit status.
pub fn main() -> i32 {
    let cancel = if std::env::args().nth(1).as_deref() == Some("worker") {
        // A worker stops its filter on the first signal, silently (its host
        // says what happens), and quits on the second.
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(CANCELLED);
            }
        });
        cancel
    } else {
        stop_on_ctrl_c()
    };
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            e.print().ok();
            return code;
        }
    };
    match dispatch(cli, &cancel) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("restyle: error: {e}");
            exit_code(&e)
        }
    }
}

/// The CLI's one exit-code scheme (README, "Exit status"): 2 for a mistake
/// in how it was asked (arguments, parameters, filter names, a pipeline
/// file), 130 when cancelled, 1 when the work on a file failed.
pub fn exit_code(e: &Error) -> i32 {
    match e {
        Error::Usage(_) | Error::Param(_) | Error::UnknownFilter(_) | Error::Pipeline { .. } => 2,
        Error::Cancelled => CANCELLED,
        _ => 1,
    }
}
