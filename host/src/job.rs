//! One file through a plan (read, run, write), and many files in parallel.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use restyle_sdk::Document;

use crate::curves_file::{prepare_curves, read_curves};
use crate::error::{Error, Result};
use crate::files::{commit_all, ensure_parent, refuse_overwriting_inputs, same_file};
use crate::imageio::{
    is_image_path, output_format, prepare_image, prepare_image_with, read_image_with_metadata,
};
use crate::pipeline::{LoadedInputs, Plan};
use crate::registry::Registry;
use crate::services::{Services, level};

/// The files of one job.
#[derive(Clone, Debug)]
pub struct JobFiles {
    /// Input image.
    pub input: PathBuf,
    /// Output image.
    pub output: PathBuf,
    /// Curves to load into the document.
    pub curves: Option<PathBuf>,
    /// Where to write the document's curves afterwards.
    pub save_curves: Option<PathBuf>,
}

impl JobFiles {
    /// Refuse any output that would overwrite an input (the image, the
    /// curves, or a file the plan reads: its pipeline file, a template named
    /// in a parameter), or each other.
    pub fn check(&self, plan: &Plan) -> Result<()> {
        self.check_against(&self.inputs(plan))
    }

    /// Every file the job reads: the image, the curves, and the files the
    /// plan names.
    pub fn inputs(&self, plan: &Plan) -> Vec<PathBuf> {
        let mut read = vec![self.input.clone()];
        read.extend(self.curves.iter().cloned());
        read.extend(plan.files_read());
        read
    }

    fn check_against(&self, read: &[PathBuf]) -> Result<()> {
        let inputs: Vec<&Path> = read.iter().map(PathBuf::as_path).collect();
        refuse_overwriting_inputs(&self.output, &inputs)?;
        if let Some(s) = &self.save_curves {
            refuse_overwriting_inputs(s, &inputs)?;
            if same_file(s, &self.output) {
                return Err(Error::Usage(format!(
                    "{}: the curves output and the image output are the same file",
                    s.display()
                )));
            }
        }
        // Refused before any work, not after the filters ran.
        output_format(&self.output).map(|_| ())
    }
}

/// Read, run the plan, write. Nothing is written unless every step worked.
/// The steps' declared inputs are checked and read first, so a missing or
/// broken one stops the job before any work.
pub fn run_job(
    plan: &Plan,
    registry: &Registry,
    files: &JobFiles,
    make_services: &dyn Fn(&str) -> Services,
) -> Result<Document> {
    files.check(plan)?;
    plan.check_inputs(registry)?;
    let inputs = plan.load_inputs()?;
    run_job_with(plan, registry, files, &inputs, make_services)
}

/// [`run_job`] with the steps' inputs already read (a batch reads them
/// once for all its files).
pub fn run_job_with(
    plan: &Plan,
    registry: &Registry,
    files: &JobFiles,
    inputs: &LoadedInputs,
    make_services: &dyn Fn(&str) -> Services,
) -> Result<Document> {
    let read = files.inputs(plan);
    files.check_against(&read)?;
    let (image, metadata) = read_image_with_metadata(&files.input)?;
    let mut doc = Document::new(image);
    if let Some(c) = &files.curves {
        let file = read_curves(c)?;
        restyle_sdk::curves::check_limits(&file.curves, doc.image.width(), doc.image.height())
            .map_err(|message| crate::error::Error::Curves {
                path: c.clone(),
                message,
            })?;
        doc = doc.with_curves_file(file);
    }
    let label = files
        .input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let doc = plan.run_with(registry, doc, inputs, &label, make_services)?;
    // Asked to stop after the last filter's last check: still nothing is
    // written, and the run says it was cancelled.
    if make_services(&label).is_cancelled() {
        return Err(Error::Cancelled);
    }
    if plan.require_curves && doc.curves.is_empty() {
        let why = doc
            .meta
            .get(FOUND_NOTHING)
            .and_then(|v| v.as_str())
            .unwrap_or("the chain returned no curves");
        return Err(Error::Refused(format!(
            "{}: no curves ({why}); nothing written (--require-curves)",
            files.input.display()
        )));
    }
    // Every output is written in full to its temp file before any is put
    // in place: a failing curves file leaves no image behind.
    ensure_parent(&files.output)?;
    let (image, notes) = prepare_image_with(&files.output, &doc.image, &metadata)?;
    let mut outputs = vec![image];
    if let Some(s) = &files.save_curves {
        ensure_parent(s)?;
        outputs.push(prepare_curves(s, &doc.curves_file())?);
    }
    // Images a filter handed over (detect's debug=DIR), under the same
    // rules: never over an input or another output, all or none.
    let mut protected: Vec<&Path> = read.iter().map(PathBuf::as_path).collect();
    protected.push(&files.output);
    protected.extend(files.save_curves.iter().map(PathBuf::as_path));
    for (path, img) in doc.output_images() {
        refuse_overwriting_inputs(&path, &protected)?;
        ensure_parent(&path)?;
        outputs.push(prepare_image(&path, img)?.0);
    }
    commit_all(outputs)?;
    if !notes.is_empty() {
        let services = make_services(&label);
        for n in notes {
            services.print(level::WARNING, &format!("{}: {n}", files.output.display()));
        }
    }
    Ok(doc)
}

/// The `meta` key a filter sets, with the reason, when it looked for
/// something and found nothing (`detect`: no product above its confidence).
pub const FOUND_NOTHING: &str = "found_nothing";

/// Options of a batch run.
#[derive(Clone, Debug)]
pub struct BatchOptions {
    /// Output folder: each result is `OUTDIR/<input file name>`.
    pub out_dir: PathBuf,
    /// Read curves from `DIR/<input stem>.curves.json`.
    pub curves_dir: Option<PathBuf>,
    /// Write `OUTDIR/<input stem>.curves.json` for each result.
    pub save_curves: bool,
    /// Worker threads (0 = one per core).
    pub jobs: usize,
    /// Set to stop: running filters are asked to stop, files not started
    /// are skipped.
    pub cancel: Arc<AtomicBool>,
}

/// What a batch did.
#[derive(Debug, Default)]
pub struct BatchReport {
    /// Inputs that were processed.
    pub done: Vec<PathBuf>,
    /// Of those, the ones where a filter found nothing (`meta.found_nothing`
    /// set and no curves, as `detect` leaves them): counted apart so
    /// "done" does not hide them.
    pub found_nothing: Vec<PathBuf>,
    /// Inputs that failed, with the reason.
    pub failed: Vec<(PathBuf, String)>,
    /// Inputs not written because the user asked to stop.
    pub cancelled: Vec<PathBuf>,
}

/// What became of one file of a batch.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Written; whether a filter found nothing.
    Done {
        /// A filter set `meta.found_nothing` and left no curves.
        found_nothing: bool,
    },
    /// Not written, for this reason.
    Failed(String),
    /// Not written: the user asked to stop.
    Cancelled,
}

/// How a batch shows itself: the services for each file's filters, and a
/// call as each file ends (from worker threads, in any order).
pub trait BatchFrontend: Sync {
    /// Services for one filter call on one file.
    fn services(&self, label: &str) -> Services;
    /// `input` ended so.
    fn file_done(&self, input: &Path, outcome: &Outcome);
}

/// Expand folders into the images they hold (sorted, not recursive).
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let rd = std::fs::read_dir(p).map_err(|e| Error::io(p, e))?;
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|f| f.is_file() && is_image_path(f))
                .collect();
            files.sort();
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn batch_files(input: &Path, opts: &BatchOptions) -> JobFiles {
    let name = input.file_name().unwrap_or_default();
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    JobFiles {
        input: input.to_owned(),
        output: opts.out_dir.join(name),
        curves: opts
            .curves_dir
            .as_ref()
            .map(|d| d.join(format!("{stem}.curves.json"))),
        save_curves: opts
            .save_curves
            .then(|| opts.out_dir.join(format!("{stem}.curves.json"))),
    }
}

/// Run a plan over many inputs in parallel. One file's failure (even a
/// plugin panic) is reported and the others carry on.
pub fn run_batch(
    plan: &Plan,
    registry: &Registry,
    inputs: &[PathBuf],
    opts: &BatchOptions,
    frontend: &dyn BatchFrontend,
) -> Result<BatchReport> {
    let inputs = expand_inputs(inputs)?;
    if inputs.is_empty() {
        return Err(Error::Usage("batch: no input images found".to_owned()));
    }
    // Two inputs with one file name would write the same output; with
    // saved curves, two with one stem (car.png, car.jpg) the same curves
    // file. Refused before any work, naming both.
    let mut names = std::collections::HashMap::new();
    let mut stems = std::collections::HashMap::new();
    for i in &inputs {
        if let Some(prev) = names.insert(i.file_name().unwrap_or_default().to_owned(), i) {
            return Err(Error::Usage(format!(
                "batch: {} and {} would both be written to {}",
                prev.display(),
                i.display(),
                opts.out_dir
                    .join(i.file_name().unwrap_or_default())
                    .display()
            )));
        }
        if let Some(saved) = batch_files(i, opts).save_curves
            && let Some(prev) = stems.insert(saved.clone(), i)
        {
            return Err(Error::Usage(format!(
                "batch: {} and {} would both save their curves to {}",
                prev.display(),
                i.display(),
                saved.display()
            )));
        }
    }
    // Shared inputs (a sketch for every file) are checked and read once,
    // before any file: a broken one fails the batch, not each file.
    plan.check_inputs(registry)?;
    let shared = plan.load_inputs()?;
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| Error::io(&opts.out_dir, e))?;

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs)
        .build()
        .map_err(|e| Error::Usage(format!("cannot start worker threads: {e}")))?;
    let cancel = &opts.cancel;
    let results: Vec<(PathBuf, Outcome)> = pool.install(|| {
        inputs
            .par_iter()
            .map(|input| {
                if cancel.load(Ordering::Relaxed) {
                    return (input.clone(), Outcome::Cancelled);
                }
                let files = batch_files(input, opts);
                let make = |label: &str| frontend.services(label);
                // A bug in the host must not end the other files either.
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_job_with(plan, registry, &files, &shared, &make)
                }));
                let r = match r {
                    Ok(Ok(doc)) => Outcome::Done {
                        found_nothing: doc.curves.is_empty()
                            && doc.meta.contains_key(FOUND_NOTHING),
                    },
                    Ok(Err(Error::Cancelled)) => Outcome::Cancelled,
                    Ok(Err(e)) => Outcome::Failed(e.to_string()),
                    Err(_) => Outcome::Failed("internal error (panic) while processing".to_owned()),
                };
                frontend.file_done(input, &r);
                (input.clone(), r)
            })
            .collect()
    });
    let mut report = BatchReport::default();
    for (p, r) in results {
        match r {
            Outcome::Done { found_nothing } => {
                if found_nothing {
                    report.found_nothing.push(p.clone());
                }
                report.done.push(p);
            }
            Outcome::Failed(e) => report.failed.push((p, e)),
            Outcome::Cancelled => report.cancelled.push(p),
        }
    }
    Ok(report)
}
