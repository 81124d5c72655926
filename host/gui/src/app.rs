//! The window: a side panel (file, detection, curves, chain, the selected
//! step's parameters), the canvas (picture, preview, curves), and a status
//! line (progress, cancel, errors).
//!
//! Every edit goes through [`crate::edit`] and is recorded in
//! [`crate::history`]; while a target is dragged the preview mesh follows
//! the warp's map service; on release the exact warp renders off the UI
//! thread, and a newer edit cancels a render still running.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use restyle_host::curves_file::{read_curves, write_curves};
use restyle_host::files::refuse_overwriting_inputs;
use restyle_host::imageio::{prepare_image_with, read_image_with_metadata};
use restyle_host::pipeline::{Plan, Step, read_pipeline, single_step};
use restyle_host::registry::{PreviewMap, Registry};
use restyle_host::templates::TemplateEntry;
use restyle_sdk::geometry::Point;
use restyle_sdk::image::{ColorLayout, Pixels};
use restyle_sdk::{Curve, CurvesFile, Document, Image};
use serde_json::{Map, Value};

use crate::edit::{self, Hit, Layer};
use crate::files::{Chooser, Purpose as FilePurpose};
use crate::history::History;
use crate::preview::PreviewMesh;
use crate::settings::Settings;
use crate::view::View;
use crate::widgets;
use crate::work::{Job, Purpose};

/// How the window starts.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Image to open.
    pub image: Option<PathBuf>,
    /// Curves file to load with it.
    pub curves: Option<PathBuf>,
    /// Pipeline file to load as the chain.
    pub pipeline: Option<PathBuf>,
    /// Where the settings live (`None`: nothing remembered).
    pub settings: Option<PathBuf>,
}

/// What undo and redo restore: the curves and the chain.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Snapshot {
    /// The curves being edited.
    pub curves: Vec<Curve>,
    /// The filter chain.
    pub plan: Plan,
}

/// What the canvas shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Show {
    /// The edit: the preview (or the exact result once rendered).
    Edit,
    /// The picture as it was.
    Before,
    /// Before on the left, the edit on the right of a movable divider.
    Split,
}

struct Picture {
    path: PathBuf,
    image: Image,
    /// Its ICC profile and density, carried to *Export image…*.
    metadata: restyle_host::imageio::Metadata,
    texture: egui::TextureHandle,
    size: Vec2,
}

/// The live preview: the mesh for the current sources, the map session
/// opened for them, and the mesh moved for the current targets.
struct Live {
    sources: Vec<restyle_sdk::geometry::BezierChain>,
    mesh: PreviewMesh,
    map: Option<PreviewMap>,
    warped: Vec<Point>,
    folded: Vec<bool>,
}

#[derive(Clone, Copy, Debug)]
enum Drag {
    Point { curve: usize, point: usize },
    Curve { curve: usize, last: Point },
    Pan,
    Add { curve: usize },
    Split,
}

/// The Restyle window.
pub struct RestyleApp {
    registry: Arc<Registry>,
    templates: Vec<TemplateEntry>,
    settings: Settings,
    settings_path: Option<PathBuf>,
    picture: Option<Picture>,
    curves_path: Option<PathBuf>,
    /// What the user edits (undo restores it).
    pub state: Snapshot,
    meta: Map<String, Value>,
    history: History<Snapshot>,
    saved: Snapshot,
    generation: u64,
    view: Option<View>,
    /// Which chains edits change.
    pub layer: Layer,
    /// The selected curve.
    pub selected: Option<usize>,
    selected_step: Option<usize>,
    drag: Option<Drag>,
    live: Option<Live>,
    result: Option<(u64, egui::TextureHandle, Image)>,
    /// What the canvas shows.
    pub show: Show,
    split: f32,
    job: Option<Job>,
    export_after_render: Option<PathBuf>,
    errors: Vec<String>,
    log: Vec<(u8, String)>,
    show_log: bool,
    chooser: Option<Chooser>,
    confirm_quit: bool,
    quit_after_save: bool,
    allow_quit: bool,
    add_mode: bool,
    /// Where the context menu was opened, in image coordinates.
    menu_at: Option<Point>,
    /// A slider drag in a filter panel is under way (one undo step).
    param_drag: bool,
    /// Whether the first frame with the picture was logged.
    first_frame_logged: bool,
    /// The step and parameter a file chooser is open for.
    param_file: Option<(usize, String)>,
    new_step: String,
    canvas: Rect,
}

impl RestyleApp {
    /// A window on `registry`, opening what `options` names.
    pub fn new(ctx: &egui::Context, registry: Registry, options: Options) -> Self {
        // Curve labels and file names come from users' files: a glyph no
        // bundled font has is drawn as a box, not a panic.
        ctx.set_missing_glyph_policy(egui::epaint::text::MissingGlyphPolicy::Tofu);
        let templates = restyle_host::templates::discover();
        let (settings, note) = options
            .settings
            .as_deref()
            .map(Settings::load)
            .unwrap_or_default();
        let mut app = Self {
            registry: Arc::new(registry),
            templates: templates.templates,
            settings,
            settings_path: options.settings.clone(),
            picture: None,
            curves_path: None,
            state: Snapshot::default(),
            meta: Map::new(),
            history: History::new(200),
            saved: Snapshot::default(),
            generation: 0,
            view: None,
            layer: Layer::Target,
            selected: None,
            selected_step: None,
            drag: None,
            live: None,
            result: None,
            show: Show::Edit,
            split: 0.5,
            job: None,
            export_after_render: None,
            errors: Vec::new(),
            log: Vec::new(),
            show_log: false,
            chooser: None,
            confirm_quit: false,
            quit_after_save: false,
            allow_quit: false,
            add_mode: false,
            first_frame_logged: false,
            param_drag: false,
            menu_at: None,
            param_file: None,
            new_step: "warp".into(),
            canvas: Rect::NOTHING,
        };
        for w in app
            .registry
            .all_warnings()
            .into_iter()
            .chain(templates.warnings)
        {
            app.log.push((1, w));
        }
        if let Some(n) = note {
            app.log.push((1, n));
        }
        // The chain a new user starts from: the README's main job.
        if let Ok(plan) = Self::default_plan(&app.registry) {
            app.state.plan = plan;
        }
        if let Some(p) = &options.pipeline {
            app.load_pipeline(p);
        }
        if let Some(p) = &options.image {
            app.open_image(ctx, p);
        }
        if let Some(c) = &options.curves {
            app.load_curves(c);
        }
        app.saved = app.state.clone();
        app.history = History::new(200);
        app
    }

    fn default_plan(registry: &Registry) -> restyle_host::Result<Plan> {
        let mut plan = Plan::default();
        for f in ["detect", "warp"] {
            plan.steps.extend(single_step(registry, f, &[])?.steps);
        }
        Ok(plan)
    }

    /// Whether there are edits not saved.
    pub fn is_dirty(&self) -> bool {
        self.state.curves != self.saved.curves
    }

    /// The errors shown (newest last).
    pub fn errors(&self) -> &[String] {
        &self.errors
    }

    /// Whether work is running.
    pub fn busy(&self) -> bool {
        self.job.is_some()
    }

    fn error(&mut self, e: impl Into<String>) {
        let e = e.into();
        self.log.push((0, e.clone()));
        self.errors.push(e);
    }

    fn info(&mut self, s: impl Into<String>) {
        self.log.push((2, s.into()));
    }

    // ---- files ----

    /// Open an image; the curves are kept only if it has the same size.
    pub fn open_image(&mut self, ctx: &egui::Context, path: &Path) {
        let (image, metadata) = match read_image_with_metadata(path) {
            Ok(i) => i,
            Err(e) => return self.error(e.to_string()),
        };
        let texture = texture_of(ctx, &image);
        let size = Vec2::new(image.width() as f32, image.height() as f32);
        if self.picture.as_ref().is_some_and(|p| p.size != size) && !self.state.curves.is_empty() {
            self.record();
            self.state.curves.clear();
            self.info("curves cleared: the new picture has another size");
        }
        self.picture = Some(Picture {
            path: path.to_owned(),
            image,
            metadata,
            texture,
            size,
        });
        self.view = None;
        self.live = None;
        self.result = None;
        self.settings.opened(path);
        self.save_settings();
        self.info(format!("opened {}", path.display()));
        self.edited();
    }

    /// Load a curves file (an undoable edit).
    pub fn load_curves(&mut self, path: &Path) {
        let file = match read_curves(path) {
            Ok(f) => f,
            Err(e) => return self.error(e.to_string()),
        };
        if let Some(p) = &self.picture
            && let Err(m) =
                restyle_sdk::curves::check_limits(&file.curves, p.image.width(), p.image.height())
        {
            return self.error(format!("{}: {m}", path.display()));
        }
        self.record();
        self.state.curves = file.curves;
        self.meta = file.meta;
        self.curves_path = Some(path.to_owned());
        self.saved.curves = self.state.curves.clone();
        self.selected = None;
        self.edited();
    }

    fn save_curves(&mut self, path: &Path) -> bool {
        if let Some(p) = &self.picture
            && let Err(e) = refuse_overwriting_inputs(path, &[&p.path])
        {
            self.error(e.to_string());
            return false;
        }
        let file = CurvesFile {
            curves: self.state.curves.clone(),
            meta: self.meta.clone(),
            extra: Map::new(),
        };
        match write_curves(path, &file) {
            Ok(()) => {
                self.saved.curves = self.state.curves.clone();
                self.curves_path = Some(path.to_owned());
                self.info(format!("saved {}", path.display()));
                true
            }
            Err(e) => {
                self.error(e.to_string());
                false
            }
        }
    }

    fn write_text(&mut self, path: &Path, text: &str) -> bool {
        let inputs: Vec<&Path> = self.picture.iter().map(|p| p.path.as_path()).collect();
        let r = refuse_overwriting_inputs(path, &inputs).and_then(|_| {
            restyle_host::files::write_atomic(path, |w| {
                w.write_all(text.as_bytes())
                    .map_err(|e| restyle_host::Error::io(path, e))
            })
        });
        match r {
            Ok(()) => {
                self.info(format!("saved {}", path.display()));
                true
            }
            Err(e) => {
                self.error(e.to_string());
                false
            }
        }
    }

    /// Load a pipeline file as the chain (checked against the filters).
    pub fn load_pipeline(&mut self, path: &Path) {
        // Read as `restyle run` reads it: size cap, inputs relative to it.
        match read_pipeline(path, &self.registry) {
            Ok(plan) => {
                self.record();
                self.state.plan = plan;
                self.selected_step = None;
            }
            Err(e) => self.error(e.to_string()),
        }
    }

    fn import_svg(&mut self, path: &Path) {
        let r = std::fs::read_to_string(path)
            .map_err(|e| e.to_string())
            .and_then(|t| crate::svg::import(&t));
        let paths = match r {
            Ok(p) => p,
            Err(e) => return self.error(format!("{}: {e}", path.display())),
        };
        let mut curves = self.state.curves.clone();
        match crate::svg::merge(&mut curves, paths) {
            Ok((added, changed)) => {
                self.record();
                self.state.curves = curves;
                self.info(format!(
                    "{}: {added} curve(s) added, {changed} changed",
                    path.display()
                ));
                self.edited();
            }
            Err(e) => self.error(format!("{}: {e}", path.display())),
        }
    }

    /// Write the rendered result, with the picture's profile and density.
    pub fn export_image(&mut self, path: &Path) {
        let Some((g, _, img)) = &self.result else {
            return self.error("nothing rendered yet");
        };
        if *g != self.generation {
            return self.error("the rendered image is older than the edit; render again");
        }
        let img = img.clone();
        let inputs: Vec<&Path> = self.picture.iter().map(|p| p.path.as_path()).collect();
        // The picture's profile and density go with it, as on the command line.
        let meta = self
            .picture
            .as_ref()
            .map(|p| p.metadata.clone())
            .unwrap_or_default();
        let r = refuse_overwriting_inputs(path, &inputs).and_then(|_| {
            let (pending, notes) = prepare_image_with(path, &img, &meta)?;
            pending.commit()?;
            Ok(notes)
        });
        match r {
            Ok(notes) => {
                for n in notes {
                    self.log.push((1, format!("{}: {n}", path.display())));
                }
                self.info(format!("exported {}", path.display()));
            }
            Err(e) => self.error(e.to_string()),
        }
    }

    fn save_settings(&mut self) {
        if let Some(p) = &self.settings_path
            && let Err(e) = self.settings.save(p)
        {
            self.log.push((1, e));
        }
    }

    fn choose(&mut self, purpose: FilePurpose) {
        let dir = start_dir(self.picture.as_ref().map(|p| p.path.as_path()));
        let stem = self
            .picture
            .as_ref()
            .and_then(|p| p.path.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "restyle".into());
        let name = match purpose {
            FilePurpose::SaveCurves => format!("{stem}.curves.json"),
            FilePurpose::ExportSvg => format!("{stem}.curves.svg"),
            FilePurpose::ExportImage => format!("{stem}.restyled.png"),
            FilePurpose::SavePipeline => "chain.toml".into(),
            _ => String::new(),
        };
        self.chooser = Some(Chooser::new(purpose, dir, name));
    }

    fn chosen(&mut self, ctx: &egui::Context, purpose: FilePurpose, path: PathBuf) {
        match purpose {
            FilePurpose::OpenImage => self.open_image(ctx, &path),
            FilePurpose::OpenCurves => self.load_curves(&path),
            FilePurpose::SaveCurves => {
                if self.save_curves(&path) && self.quit_after_save {
                    self.allow_quit = true;
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
            FilePurpose::ExportSvg => {
                let (w, h) = self
                    .picture
                    .as_ref()
                    .map_or((0, 0), |p| (p.image.width(), p.image.height()));
                let text = crate::svg::export(&self.state.curves, w, h);
                self.write_text(&path, &text);
            }
            FilePurpose::ImportSvg => self.import_svg(&path),
            FilePurpose::ExportImage => {
                if self.result.as_ref().is_some_and(|r| r.0 == self.generation) {
                    self.export_image(&path);
                } else {
                    self.export_after_render = Some(path);
                    self.render(ctx);
                }
            }
            FilePurpose::OpenPipeline => self.load_pipeline(&path),
            FilePurpose::SavePipeline => {
                let text = self.state.plan.to_toml();
                self.write_text(&path, &text);
            }
            FilePurpose::Parameter => {
                if let Some((step, key)) = self.param_file.take()
                    && step < self.state.plan.steps.len()
                {
                    self.record();
                    let filter = self.state.plan.steps[step].filter.clone();
                    let s = &mut self.state.plan.steps[step];
                    // A declared input (`sketch`, `sketch_curves`) or a
                    // file parameter.
                    let taken = self.registry.find(&filter).is_ok_and(|(_, desc)| {
                        restyle_host::inputs::give(desc, &mut s.inputs, &key, &path)
                    });
                    if !taken {
                        s.params
                            .0
                            .insert(key, Value::from(path.display().to_string()));
                    }
                    self.generation += 1;
                }
            }
        }
    }

    // ---- edits ----

    fn record(&mut self) {
        self.history.record(&self.state);
    }

    /// Something changed: the preview follows, a running render is stale.
    fn edited(&mut self) {
        self.generation += 1;
        if let Some(j) = &self.job
            && j.purpose != Purpose::Detect
        {
            j.cancel();
        }
        self.refresh_live();
    }

    /// Undo the last edit.
    pub fn undo(&mut self) {
        if let Some(s) = self.history.undo(&self.state) {
            self.state = s;
            self.clamp_selection();
            self.edited();
        }
    }

    /// Redo the last undone edit.
    pub fn redo(&mut self) {
        if let Some(s) = self.history.redo(&self.state) {
            self.state = s;
            self.clamp_selection();
            self.edited();
        }
    }

    fn clamp_selection(&mut self) {
        if self.selected.is_some_and(|s| s >= self.state.curves.len()) {
            self.selected = None;
        }
        if self
            .selected_step
            .is_some_and(|s| s >= self.state.plan.steps.len())
        {
            self.selected_step = None;
        }
    }

    /// Drag a target control point (the window's main gesture), as one
    /// undo step per call.
    pub fn drag_point(&mut self, curve: usize, point: usize, to: Point) {
        self.record();
        edit::move_point(&mut self.state.curves, self.layer, curve, point, to);
        self.edited();
    }

    /// Move a whole curve.
    pub fn drag_curve(&mut self, curve: usize, delta: Point) {
        self.record();
        edit::move_curve(&mut self.state.curves, self.layer, curve, delta);
        self.edited();
    }

    fn warp_params(&self) -> restyle_sdk::Params {
        self.state
            .plan
            .steps
            .iter()
            .find(|s| s.filter == "warp" && s.enabled)
            .map(|s| s.params.clone())
            .or_else(|| {
                single_step(&self.registry, "warp", &[])
                    .ok()
                    .map(|p| p.steps[0].params.clone())
            })
            .unwrap_or_default()
    }

    /// Rebuild the mesh when the sources changed; move it for the targets.
    fn refresh_live(&mut self) {
        let Some(pic) = &self.picture else {
            self.live = None;
            return;
        };
        let sources: Vec<_> = self.state.curves.iter().map(|c| c.source.clone()).collect();
        let dragging_sources = self.layer == Layer::Source && self.drag.is_some();
        if dragging_sources {
            return;
        }
        if self.live.as_ref().is_none_or(|l| l.sources != sources) {
            let (w, h) = (pic.image.width(), pic.image.height());
            let mesh = PreviewMesh::build(&self.state.curves, w, h);
            let map = if self.state.curves.is_empty() {
                None
            } else {
                let params = crate::preview::preview_params(&self.warp_params(), w, h);
                match self
                    .registry
                    .open_map("warp", w, h, &self.state.curves, &params)
                {
                    Ok(m) => Some(m),
                    Err(e) => {
                        self.log.push((1, format!("no live preview: {e}")));
                        None
                    }
                }
            };
            self.live = Some(Live {
                sources,
                warped: mesh.source.clone(),
                folded: vec![false; mesh.triangles.len()],
                mesh,
                map,
            });
        }
        let curves = self.state.curves.clone();
        let live = self.live.as_mut().expect("just set");
        if let Some(map) = &live.map {
            match map.update(&curves) {
                Ok(nodes) => {
                    live.warped = live.mesh.warp(&nodes, &curves);
                    live.folded = live.mesh.folded(&live.warped);
                }
                Err(e) => {
                    let e = format!("preview: {e}");
                    if self.log.last().is_none_or(|l| l.1 != e) {
                        self.log.push((1, e));
                    }
                }
            }
        }
    }

    /// Where an image point is on screen now (after the first frame).
    pub fn to_screen(&self, p: Point) -> Option<Pos2> {
        self.view.map(|v| v.to_screen(p))
    }

    /// Whether the exact render of the current edit is there.
    pub fn has_fresh_result(&self) -> bool {
        self.result.as_ref().is_some_and(|r| r.0 == self.generation)
    }

    /// The log so far `(level, line)`.
    pub fn log(&self) -> &[(u8, String)] {
        &self.log
    }

    /// How many preview triangles fold over now.
    pub fn folded_triangles(&self) -> usize {
        self.live
            .as_ref()
            .map_or(0, |l| l.folded.iter().filter(|f| **f).count())
    }

    /// The preview mesh's size (vertices, triangles), if one is built.
    pub fn mesh_size(&self) -> Option<(usize, usize)> {
        self.live
            .as_ref()
            .map(|l| (l.mesh.source.len(), l.mesh.triangles.len()))
    }

    // ---- work ----

    fn document(&self) -> Option<Document> {
        let pic = self.picture.as_ref()?;
        let mut doc = Document::new(pic.image.clone());
        doc.curves = self.state.curves.clone();
        doc.meta = self.meta.clone();
        Some(doc)
    }

    fn start(&mut self, ctx: &egui::Context, plan: Plan, purpose: Purpose) {
        let Some(doc) = self.document() else {
            return self.error("open an image first");
        };
        if let Some(j) = self.job.take() {
            j.cancel();
        }
        self.job = Some(Job::spawn(
            self.registry.clone(),
            plan,
            doc,
            purpose,
            self.generation,
            Some(ctx.clone()),
        ));
    }

    /// Run `detect` with the chosen template.
    pub fn detect(&mut self, ctx: &egui::Context) {
        let args: Vec<String> = if self.settings.template.is_empty() {
            vec![]
        } else {
            vec![format!("template={}", self.settings.template)]
        };
        match single_step(&self.registry, "detect", &args) {
            Ok(plan) => self.start(ctx, plan, Purpose::Detect),
            Err(e) => self.error(e.to_string()),
        }
    }

    /// Render the exact warp of the current edit.
    pub fn render(&mut self, ctx: &egui::Context) {
        let plan = Plan {
            steps: vec![Step {
                filter: "warp".into(),
                params: self.warp_params(),
                enabled: true,
                inputs: Vec::new(),
            }],
            ..Plan::default()
        };
        self.start(ctx, plan, Purpose::Render);
    }

    fn run_chain(&mut self, ctx: &egui::Context) {
        let plan = self.state.plan.clone();
        self.start(ctx, plan, Purpose::Chain);
    }

    /// Take a finished job's result.
    pub fn poll_job(&mut self, ctx: &egui::Context) {
        let Some(job) = &self.job else { return };
        let Some(result) = job.poll() else { return };
        let job = self.job.take().expect("checked");
        self.log.extend(job.progress().lines);
        match result {
            Err(_) if job.is_cancelled() => self.info("stopped"),
            Err(e) => self.error(e),
            Ok(doc) => {
                self.write_output_images(&doc);
                self.finish_job(ctx, &job, doc)
            }
        }
    }

    /// Images a filter handed over to be written (detect's `debug=DIR`):
    /// written as the command line writes them, never over the picture.
    fn write_output_images(&mut self, doc: &restyle_sdk::Document) {
        let picture = self.picture.as_ref().map(|p| p.path.clone());
        for (path, img) in doc.output_images() {
            if picture
                .as_ref()
                .is_some_and(|p| restyle_host::files::same_file(p, &path))
            {
                self.error(format!("{}: not written over the picture", path.display()));
                continue;
            }
            let written = restyle_host::files::ensure_parent(&path)
                .and_then(|()| restyle_host::imageio::write_image(&path, img));
            match written {
                Ok(_) => self.info(format!("wrote {}", path.display())),
                Err(e) => self.error(e.to_string()),
            }
        }
    }

    fn finish_job(&mut self, ctx: &egui::Context, job: &Job, doc: restyle_sdk::Document) {
        {
            match job.purpose {
                Purpose::Detect => {
                    if doc.curves.is_empty() {
                        let why = doc
                            .meta
                            .get(restyle_host::job::FOUND_NOTHING)
                            .and_then(|v| v.as_str())
                            .unwrap_or("no curves");
                        self.error(format!("detect found nothing: {why}"));
                    } else {
                        self.record();
                        self.info(format!("detect found {} curves", doc.curves.len()));
                        self.state.curves = doc.curves;
                        self.meta = doc.meta;
                        self.selected = None;
                        self.edited();
                    }
                }
                Purpose::Render | Purpose::Chain => {
                    if job.generation == self.generation {
                        let tex = texture_of(ctx, &doc.image);
                        self.result = Some((job.generation, tex, doc.image));
                        if let Some(p) = self.export_after_render.take() {
                            self.export_image(&p);
                        }
                    }
                }
            }
        }
    }

    // ---- drawing ----

    fn side_panel(&mut self, ctx: &egui::Context, ui: &mut egui::Ui) {
        ui.heading("Restyle");
        ui.horizontal_wrapped(|ui| {
            if ui.button("Open image…").clicked() {
                self.choose(FilePurpose::OpenImage);
            }
            if !self.settings.recent.is_empty() {
                ui.menu_button("Recent", |ui| {
                    for p in self.settings.recent.clone() {
                        if ui.button(p.display().to_string()).clicked() {
                            self.open_image(ctx, &p);
                            ui.close();
                        }
                    }
                });
            }
        });
        ui.horizontal_wrapped(|ui| {
            if ui.button("Load curves…").clicked() {
                self.choose(FilePurpose::OpenCurves);
            }
            if ui.button("Save curves…").clicked() {
                self.choose(FilePurpose::SaveCurves);
            }
            if ui.button("Export SVG…").clicked() {
                self.choose(FilePurpose::ExportSvg);
            }
            if ui.button("Import SVG…").clicked() {
                self.choose(FilePurpose::ImportSvg);
            }
            if ui.button("Export image…").clicked() {
                self.choose(FilePurpose::ExportImage);
            }
        });
        ui.separator();
        ui.label("Detection");
        ui.horizontal(|ui| {
            let shown = if self.settings.template.is_empty() {
                "every car and motorcycle template".to_owned()
            } else {
                self.settings.template.clone()
            };
            let before = self.settings.template.clone();
            egui::ComboBox::from_label("Template")
                .selected_text(shown)
                .show_ui(ui, |ui| {
                    ui.selectable_value(
                        &mut self.settings.template,
                        String::new(),
                        "every car and motorcycle template",
                    );
                    for t in &self.templates {
                        let text = if t.label.is_empty() {
                            t.id.clone()
                        } else {
                            format!("{} ({})", t.label, t.id)
                        };
                        ui.selectable_value(&mut self.settings.template, t.id.clone(), text);
                    }
                });
            if before != self.settings.template {
                self.save_settings();
            }
            if ui.button("Detect").clicked() {
                self.detect(ctx);
            }
        });
        ui.separator();
        ui.horizontal(|ui| {
            ui.label("Edit");
            ui.selectable_value(&mut self.layer, Layer::Target, "targets")
                .on_hover_text("where the lines should go");
            ui.selectable_value(&mut self.layer, Layer::Source, "sources")
                .on_hover_text("correct where the lines are in the picture");
            ui.toggle_value(&mut self.add_mode, "+ curve")
                .on_hover_text("drag on the picture to draw a new curve");
        });
        self.curve_list(ui);
        ui.separator();
        self.chain_panel(ctx, ui);
    }

    fn curve_list(&mut self, ui: &mut egui::Ui) {
        let mut action: Option<(usize, &str)> = None;
        egui::ScrollArea::vertical()
            .id_salt("curves")
            .max_height(180.0)
            .show(ui, |ui| {
                if self.state.curves.is_empty() {
                    ui.weak("no curves: Detect, or load a curves file");
                }
                for (i, c) in self.state.curves.iter().enumerate() {
                    ui.horizontal(|ui| {
                        let name = if c.label.is_empty() || c.label == c.id {
                            c.id.clone()
                        } else {
                            format!("{} · {}", c.id, c.label)
                        };
                        let moved = c.target.as_ref().is_some_and(|t| *t != c.source);
                        let text = if moved { format!("{name} *") } else { name };
                        if ui
                            .selectable_label(self.selected == Some(i), text)
                            .clicked()
                        {
                            self.selected = Some(i);
                        }
                        let mut pinned = c.fixed;
                        if ui
                            .checkbox(&mut pinned, "pin")
                            .on_hover_text("a pinned line does not move in the warp")
                            .changed()
                        {
                            action = Some((i, "pin"));
                        }
                        if ui
                            .small_button("reset")
                            .on_hover_text("reset target")
                            .clicked()
                        {
                            action = Some((i, "reset"));
                        }
                        if ui
                            .small_button("del")
                            .on_hover_text("delete curve")
                            .clicked()
                        {
                            action = Some((i, "delete"));
                        }
                    });
                }
            });
        if let Some((i, what)) = action {
            self.record();
            match what {
                "pin" => edit::toggle_fixed(&mut self.state.curves, i),
                "reset" => edit::reset_target(&mut self.state.curves, i),
                _ => {
                    self.state.curves.remove(i);
                    self.selected = None;
                }
            }
            self.edited();
        }
    }

    fn chain_panel(&mut self, ctx: &egui::Context, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label("Chain");
            if ui.button("Load…").clicked() {
                self.choose(FilePurpose::OpenPipeline);
            }
            if ui.button("Save…").clicked() {
                self.choose(FilePurpose::SavePipeline);
            }
            if ui.button("Run chain").clicked() {
                self.run_chain(ctx);
            }
        });
        let mut op: Option<(usize, i32)> = None;
        let mut toggled = None;
        for (i, s) in self.state.plan.steps.iter().enumerate() {
            ui.horizontal(|ui| {
                let mut on = s.enabled;
                if ui
                    .checkbox(&mut on, "")
                    .on_hover_text("run this step")
                    .changed()
                {
                    toggled = Some(i);
                }
                if ui
                    .selectable_label(
                        self.selected_step == Some(i),
                        format!("{}. {}", i + 1, s.filter),
                    )
                    .clicked()
                {
                    self.selected_step = Some(i);
                }
                if ui.small_button("up").clicked() {
                    op = Some((i, -1));
                }
                if ui.small_button("down").clicked() {
                    op = Some((i, 1));
                }
                if ui.small_button("x").clicked() {
                    op = Some((i, 0));
                }
            });
        }
        if let Some(i) = toggled {
            self.record();
            self.state.plan.steps[i].enabled ^= true;
            self.generation += 1;
        }
        if let Some((i, d)) = op {
            self.record();
            let steps = &mut self.state.plan.steps;
            if d == 0 {
                steps.remove(i);
                self.selected_step = None;
            } else {
                let j = i as i32 + d;
                if j >= 0 && (j as usize) < steps.len() {
                    steps.swap(i, j as usize);
                    self.selected_step = Some(j as usize);
                }
            }
            self.generation += 1;
        }
        ui.horizontal(|ui| {
            egui::ComboBox::from_label("step")
                .selected_text(self.new_step.clone())
                .show_ui(ui, |ui| {
                    for id in self.registry.filter_ids() {
                        ui.selectable_value(&mut self.new_step, id.to_owned(), id);
                    }
                });
            if ui.button("Add step").clicked() {
                match single_step(&self.registry, &self.new_step, &[]) {
                    Ok(p) => {
                        self.record();
                        self.state.plan.steps.extend(p.steps);
                        self.selected_step = Some(self.state.plan.steps.len() - 1);
                    }
                    Err(e) => self.error(e.to_string()),
                }
            }
        });
        if let Some(i) = self.selected_step {
            self.step_panel(ui, i);
        }
    }

    /// The selected step's parameters, built from its descriptor.
    fn step_panel(&mut self, ui: &mut egui::Ui, i: usize) {
        let filter = self.state.plan.steps[i].filter.clone();
        let Ok((_, desc)) = self.registry.find(&filter) else {
            ui.colored_label(ui.visuals().error_fg_color, format!("{filter}: not loaded"));
            return;
        };
        let desc = desc.clone();
        let labels: Vec<String> = {
            let mut l: Vec<String> = self.state.curves.iter().map(|c| c.label.clone()).collect();
            l.sort();
            l.dedup();
            l.retain(|s| !s.is_empty());
            l
        };
        egui::CollapsingHeader::new(format!("{} — {}", desc.id, desc.label))
            .default_open(true)
            .show(ui, |ui| {
                let before = self.state.clone();
                let mut changed = false;
                let mut open_chooser = false;
                for spec in &desc.params {
                    let params = &mut self.state.plan.steps[i].params.0;
                    let mut v = params
                        .get(&spec.key)
                        .cloned()
                        .unwrap_or_else(|| spec.kind.default_value());
                    let mut pick = false;
                    if widgets::show(ui, spec, &mut v, &labels, &mut |_| pick = true) {
                        params.insert(spec.key.clone(), v);
                        changed = true;
                    }
                    if pick {
                        self.param_file = Some((i, spec.key.clone()));
                        open_chooser = true;
                    }
                }
                // Declared inputs: a file each, and its curves when taken.
                for spec in &desc.inputs {
                    let given = self.state.plan.steps[i]
                        .inputs
                        .iter()
                        .find(|(id, _)| *id == spec.id)
                        .map(|(_, f)| f.clone())
                        .unwrap_or_default();
                    let mut rows = vec![(
                        spec.id.clone(),
                        spec.label.clone(),
                        given.image,
                        spec.required,
                    )];
                    if spec.curves != restyle_sdk::Requirement::None {
                        rows.push((
                            spec.curves_key(),
                            format!("{} curves", spec.label),
                            given.curves,
                            spec.curves == restyle_sdk::Requirement::Required,
                        ));
                    }
                    for (key, label, path, required) in rows {
                        ui.horizontal(|ui| {
                            ui.label(label).on_hover_text(&spec.doc);
                            match &path {
                                Some(p) => {
                                    let name = p.file_name().map_or_else(
                                        || p.display().to_string(),
                                        |n| n.to_string_lossy().into_owned(),
                                    );
                                    ui.label(name).on_hover_text(p.display().to_string());
                                }
                                None if required => {
                                    ui.colored_label(ui.visuals().error_fg_color, "required");
                                }
                                None => {
                                    ui.weak("none");
                                }
                            }
                            if ui.button("Choose…").clicked() {
                                self.param_file = Some((i, key.clone()));
                                open_chooser = true;
                            }
                        });
                    }
                }
                if open_chooser {
                    self.choose(FilePurpose::Parameter);
                }
                let held = ui.input(|i| i.pointer.any_down());
                if changed {
                    // A slider dragged over many frames is one undo step.
                    if !self.param_drag {
                        self.history.record(&before);
                    }
                    self.param_drag = held;
                    self.generation += 1;
                    if filter == "warp" {
                        // New warp settings: a new map session, once the
                        // slider is let go (opening one is a factorisation).
                        self.live = None;
                        if !held {
                            self.refresh_live();
                        }
                    }
                }
            });
    }

    fn status_line(&mut self, ui: &mut egui::Ui) {
        if !ui.input(|i| i.pointer.any_down()) {
            self.param_drag = false;
            if self.live.is_none() && self.picture.is_some() {
                self.refresh_live();
            }
        }
        ui.horizontal(|ui| {
            if let Some(job) = &self.job {
                let p = job.progress();
                ui.add(
                    egui::ProgressBar::new(p.fraction)
                        .desired_width(220.0)
                        .text(format!("{:?}", job.purpose)),
                );
                ui.label(p.message);
                if ui.button("Cancel").clicked() {
                    job.cancel();
                }
                ui.ctx()
                    .request_repaint_after(std::time::Duration::from_millis(100));
            } else {
                let fresh = self.result.as_ref().is_some_and(|r| r.0 == self.generation);
                let folds = self.folded_triangles();
                let resized = self
                    .result
                    .as_ref()
                    .filter(|r| r.0 == self.generation)
                    .and_then(|(_, _, img)| {
                        let p = self.picture.as_ref()?;
                        let (w, h) = (img.width(), img.height());
                        ((w as f32, h as f32) != (p.size.x, p.size.y)).then_some((w, h))
                    });
                let text = match (fresh, folds) {
                    (true, _) if resized.is_some() => {
                        let (w, h) = resized.expect("checked");
                        format!("result {w}×{h} (the chain changed the size; curves hidden)")
                    }
                    (true, _) => "exact result".to_owned(),
                    (false, 0) => "preview".to_owned(),
                    (false, n) => format!("preview: {n} triangles fold over (tinted red)"),
                };
                ui.label(text);
                if ui
                    .button("Render")
                    .on_hover_text("the exact warp (Enter)")
                    .clicked()
                {
                    self.render(ui.ctx());
                }
            }
            ui.separator();
            ui.selectable_value(&mut self.show, Show::Edit, "edit");
            ui.selectable_value(&mut self.show, Show::Before, "before");
            ui.selectable_value(&mut self.show, Show::Split, "split");
            ui.separator();
            if ui.button("Fit").clicked() {
                self.view = None;
            }
            if ui.button("1:1").clicked()
                && let Some(v) = self.view
            {
                self.view = Some(v.actual_size(self.canvas));
            }
            let warnings = self.log.iter().filter(|(l, _)| *l == 1).count();
            let log_label = if warnings == 0 {
                "log".to_owned()
            } else {
                format!("log ({warnings} warnings)")
            };
            // A refused plugin or a skipped template is a warning at start:
            // the count says so without a dialog in the way.
            ui.toggle_value(&mut self.show_log, log_label);
            if self.is_dirty() {
                ui.weak("unsaved changes");
            }
        });
        if !self.errors.is_empty() {
            let mut dismiss = false;
            ui.horizontal(|ui| {
                ui.colored_label(
                    ui.visuals().error_fg_color,
                    format!("Error: {}", self.errors.last().expect("not empty")),
                );
                if ui.small_button("dismiss").clicked() {
                    dismiss = true;
                }
            });
            if dismiss {
                self.errors.clear();
            }
        }
        if self.show_log {
            egui::ScrollArea::vertical()
                .id_salt("log")
                .max_height(120.0)
                .stick_to_bottom(true)
                .show(ui, |ui| {
                    for (lvl, l) in &self.log {
                        let c = match lvl {
                            0 => ui.visuals().error_fg_color,
                            1 => ui.visuals().warn_fg_color,
                            _ => ui.visuals().text_color(),
                        };
                        ui.colored_label(c, l);
                    }
                });
        }
    }

    fn canvas_ui(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        self.canvas = rect;
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, Color32::from_gray(40));
        let Some(pic) = &self.picture else {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "Open an image (or drop one here)",
                egui::FontId::proportional(20.0),
                Color32::GRAY,
            );
            return;
        };
        let size = pic.size;
        let view = *self
            .view
            .get_or_insert_with(|| View::fit(rect.shrink(12.0), size));

        // Zoom (wheel, pinch) around the pointer; pan with the wheel's
        // other axis, a middle drag, or dragging the background.
        if let Some(at) = response.hover_pos() {
            let (zoom, scroll, ctrl) =
                ui.input(|i| (i.zoom_delta(), i.smooth_scroll_delta, i.modifiers.command));
            let mut v = view;
            if zoom != 1.0 {
                v = v.zoom_around(at, zoom);
            } else if scroll != Vec2::ZERO {
                if ctrl || scroll.x.abs() > scroll.y.abs() {
                    v = v.pan(scroll);
                } else {
                    v = v.zoom_around(at, (scroll.y / 200.0).exp());
                }
            }
            self.view = Some(v);
        }
        let view = self.view.expect("set");

        let pointer = response.interact_pointer_pos().or(response.hover_pos());
        let radius = 8.0 / view.zoom as f64;
        if response.drag_started() {
            // Where the press began, not where the pointer is once it moved
            // far enough to count as a drag.
            let origin = ui
                .input(|i| i.pointer.press_origin())
                .or(response.interact_pointer_pos())
                .unwrap_or_default();
            let at = view.to_image(origin);
            if std::env::var_os("RESTYLE_GUI_DEBUG").is_some() {
                eprintln!(
                    "drag start at screen {origin:?} image {at:?} zoom {} hit {:?}",
                    view.zoom,
                    edit::hit_test(&self.state.curves, self.layer, at, radius)
                );
            }
            let on_split = self.show == Show::Split
                && (pointer.map_or(0.0, |p| p.x) - (rect.left() + rect.width() * self.split)).abs()
                    < 6.0;
            let middle = ui.input(|i| i.pointer.middle_down());
            self.drag = if on_split {
                Some(Drag::Split)
            } else if middle {
                Some(Drag::Pan)
            } else if self.add_mode {
                self.record();
                let i = edit::add_curve(&mut self.state.curves, "", at, at + Point::new(1.0, 0.0));
                self.selected = Some(i);
                Some(Drag::Add { curve: i })
            } else {
                match edit::hit_test(&self.state.curves, self.layer, at, radius) {
                    Some(Hit::Point { curve, point }) => {
                        self.record();
                        self.selected = Some(curve);
                        Some(Drag::Point { curve, point })
                    }
                    Some(Hit::Curve { curve, .. }) => {
                        self.record();
                        self.selected = Some(curve);
                        Some(Drag::Curve { curve, last: at })
                    }
                    None => Some(Drag::Pan),
                }
            };
        }
        if response.dragged()
            && let (Some(d), Some(p)) = (self.drag, response.interact_pointer_pos())
        {
            let at = view.to_image(p);
            match d {
                Drag::Pan => self.view = Some(view.pan(response.drag_delta())),
                Drag::Split => {
                    self.split = ((p.x - rect.left()) / rect.width()).clamp(0.02, 0.98);
                }
                Drag::Point { curve, point } => {
                    edit::move_point(&mut self.state.curves, self.layer, curve, point, at);
                    self.edited();
                }
                Drag::Curve { curve, last } => {
                    edit::move_curve(&mut self.state.curves, self.layer, curve, at - last);
                    self.drag = Some(Drag::Curve { curve, last: at });
                    self.edited();
                }
                Drag::Add { curve } => {
                    let c = &mut self.state.curves[curve];
                    let a = c.source.start();
                    if a.distance(at) > 1.0
                        && let Ok(ch) = restyle_sdk::geometry::BezierChain::new(vec![
                            a,
                            a.lerp(at, 1.0 / 3.0),
                            a.lerp(at, 2.0 / 3.0),
                            at,
                        ])
                    {
                        c.source = ch;
                        c.target = None;
                    }
                }
            }
        }
        if response.drag_stopped() {
            let d = self.drag.take();
            if matches!(
                d,
                Some(Drag::Point { .. } | Drag::Curve { .. } | Drag::Add { .. })
            ) {
                self.history.discard_if_unchanged(&self.state);
                if matches!(d, Some(Drag::Add { .. })) {
                    self.add_mode = false;
                }
                self.edited();
                // The exact result, off the UI thread.
                if self.layer == Layer::Target && !self.state.curves.is_empty() {
                    self.render(ui.ctx());
                }
            }
        }
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            self.selected =
                match edit::hit_test(&self.state.curves, self.layer, view.to_image(p), radius) {
                    Some(Hit::Point { curve, .. } | Hit::Curve { curve, .. }) => Some(curve),
                    None => None,
                };
        }
        // Right click on a curve: the operations that need a place — the
        // place clicked, not where the pointer is once it is in the menu.
        if response.secondary_clicked() {
            self.menu_at = pointer.map(|p| view.to_image(p));
        }
        let menu_at = self.menu_at;
        response.context_menu(|ui| {
            let Some(at) = menu_at else { return };
            match edit::hit_test(&self.state.curves, self.layer, at, radius * 1.5) {
                Some(Hit::Point { curve, point }) => {
                    if point % 3 == 0 && ui.button("Delete this point").clicked() {
                        self.record();
                        if !edit::delete_anchor(&mut self.state.curves, self.layer, curve, point) {
                            self.error("a curve's end points (and its last segment) stay");
                        }
                        self.edited();
                        ui.close();
                    }
                }
                Some(Hit::Curve { curve, u }) => {
                    if ui.button("Split segment here").clicked() {
                        self.record();
                        edit::split_segment(&mut self.state.curves, self.layer, curve, u);
                        self.edited();
                        ui.close();
                    }
                    let pinned = self.state.curves[curve].fixed;
                    if ui.button(if pinned { "Unpin" } else { "Pin" }).clicked() {
                        self.record();
                        edit::toggle_fixed(&mut self.state.curves, curve);
                        self.edited();
                        ui.close();
                    }
                    if ui.button("Delete curve").clicked() {
                        self.record();
                        self.state.curves.remove(curve);
                        self.selected = None;
                        self.edited();
                        ui.close();
                    }
                }
                None => {
                    ui.weak("right-click a curve or point");
                }
            }
        });

        if !self.first_frame_logged
            && let Some(t) = crate::STARTED.get()
        {
            self.first_frame_logged = true;
            let line = format!(
                "first frame with the picture {:.0} ms after start",
                t.elapsed().as_secs_f64() * 1e3
            );
            if std::env::var_os("RESTYLE_GUI_DEBUG").is_some() {
                eprintln!("{line}");
            }
            self.log.push((2, line));
        }
        let pic = self.picture.as_ref().expect("checked");
        let full = Rect::from_min_size(view.to_screen(Point::default()), size * view.zoom);
        let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
        let fresh = self.result.as_ref().filter(|r| r.0 == self.generation);
        // A chain may change the size (`sketch` gives the sketch's): its
        // result is drawn at its own size, and the picture's curves, which
        // do not belong to it, are not drawn over it.
        let resized = fresh
            .is_some_and(|(_, _, img)| Vec2::new(img.width() as f32, img.height() as f32) != size);
        let draw_edit = |painter: &egui::Painter| {
            if let Some((_, tex, img)) = fresh {
                let own = Vec2::new(img.width() as f32, img.height() as f32) * view.zoom;
                painter.image(
                    tex.id(),
                    Rect::from_min_size(full.min, own),
                    uv,
                    Color32::WHITE,
                );
            } else if let Some(live) = &self.live
                && live.map.is_some()
            {
                painter.add(live_mesh(live, &view, pic.texture.id(), size));
            } else {
                painter.image(pic.texture.id(), full, uv, Color32::WHITE);
            }
        };
        match self.show {
            Show::Before => {
                painter.image(pic.texture.id(), full, uv, Color32::WHITE);
            }
            Show::Edit => draw_edit(&painter),
            Show::Split => {
                let x = rect.left() + rect.width() * self.split;
                let left = Rect::from_min_max(rect.min, Pos2::new(x, rect.max.y));
                let right = Rect::from_min_max(Pos2::new(x, rect.min.y), rect.max);
                ui.painter_at(left)
                    .image(pic.texture.id(), full, uv, Color32::WHITE);
                draw_edit(&ui.painter_at(right));
                painter.line_segment(
                    [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
                    Stroke::new(2.0, Color32::WHITE),
                );
            }
        }
        if self.show == Show::Edit
            && fresh.is_none()
            && let Some(live) = &self.live
        {
            painter.add(fold_tint(live, &view));
        }
        if !(resized && self.show == Show::Edit) {
            draw_curves(
                &painter,
                &self.state.curves,
                &view,
                self.selected,
                self.layer,
                self.show,
            );
        }
    }
}

/// The preview: the source picture on the mesh, vertices where the map
/// sends them.
fn live_mesh(live: &Live, view: &View, texture: egui::TextureId, size: Vec2) -> egui::Shape {
    let mut mesh = egui::Mesh::with_texture(texture);
    mesh.vertices = live
        .warped
        .iter()
        .zip(&live.mesh.source)
        .map(|(w, s)| egui::epaint::Vertex {
            pos: view.to_screen(*w),
            uv: Pos2::new(s.x as f32 / size.x, s.y as f32 / size.y),
            color: Color32::WHITE,
        })
        .collect();
    mesh.indices = live.mesh.triangles.iter().flatten().copied().collect();
    egui::Shape::mesh(mesh)
}

/// Folded triangles, tinted red so the user sees where the warp tears.
fn fold_tint(live: &Live, view: &View) -> egui::Shape {
    let mut mesh = egui::Mesh::default();
    let tint = Color32::from_rgba_unmultiplied(255, 0, 0, 110);
    for (t, f) in live.mesh.triangles.iter().zip(&live.folded) {
        if !*f {
            continue;
        }
        let base = mesh.vertices.len() as u32;
        for &i in t {
            mesh.colored_vertex(view.to_screen(live.warped[i as usize]), tint);
        }
        mesh.add_triangle(base, base + 1, base + 2);
    }
    egui::Shape::mesh(mesh)
}

fn chain_points(ch: &restyle_sdk::geometry::BezierChain, view: &View) -> Vec<Pos2> {
    let n = ch.segment_count();
    let steps = 24 * n;
    (0..=steps)
        .map(|k| view.to_screen(ch.eval(n as f64 * k as f64 / steps as f64)))
        .collect()
}

/// Curves as in the paper's figures: the line, its control polygon and
/// points, its label. Sources blue (dashed where a target differs), targets
/// green, pinned curves orange, the selected one thicker.
fn draw_curves(
    painter: &egui::Painter,
    curves: &[Curve],
    view: &View,
    selected: Option<usize>,
    layer: Layer,
    show: Show,
) {
    let blue = Color32::from_rgb(60, 130, 255);
    let green = Color32::from_rgb(40, 200, 90);
    let orange = Color32::from_rgb(255, 150, 40);
    for (i, c) in curves.iter().enumerate() {
        let sel = selected == Some(i);
        let w = if sel { 3.0 } else { 1.8 };
        let moved = c.target.as_ref().is_some_and(|t| *t != c.source);
        let edited_chain = edit::chain(c, layer);
        if show == Show::Before || layer == Layer::Source || !moved {
            let colour = if c.fixed { orange } else { blue };
            painter.add(egui::Shape::line(
                chain_points(&c.source, view),
                Stroke::new(w, colour),
            ));
        } else {
            painter.extend(egui::Shape::dashed_line(
                &chain_points(&c.source, view),
                Stroke::new(1.2, blue),
                6.0,
                4.0,
            ));
            let colour = if c.fixed { orange } else { green };
            painter.add(egui::Shape::line(
                chain_points(c.target_or_source(), view),
                Stroke::new(w, colour),
            ));
        }
        if show != Show::Before && (sel || curves.len() <= 40) {
            let pts: Vec<Pos2> = edited_chain
                .points()
                .iter()
                .map(|p| view.to_screen(*p))
                .collect();
            let poly = Color32::from_rgba_unmultiplied(230, 230, 230, if sel { 200 } else { 90 });
            for k in 0..pts.len().saturating_sub(1) {
                // Handles hang off anchors: draw anchor→handle only.
                if k % 3 != 1 {
                    painter.line_segment([pts[k], pts[k + 1]], Stroke::new(1.0, poly));
                }
            }
            for (k, p) in pts.iter().enumerate() {
                if k % 3 == 0 {
                    painter.rect_filled(Rect::from_center_size(*p, Vec2::splat(7.0)), 1.0, poly);
                } else {
                    painter.circle_filled(*p, 3.0, poly);
                }
            }
        }
        let label = if c.label.is_empty() { &c.id } else { &c.label };
        let at = view.to_screen(edited_chain.eval(edited_chain.segment_count() as f64 * 0.5));
        painter.text(
            at + Vec2::new(4.0, -4.0),
            egui::Align2::LEFT_BOTTOM,
            if c.fixed {
                format!("[pin] {label}")
            } else {
                label.clone()
            },
            egui::FontId::proportional(12.0),
            Color32::from_rgb(250, 250, 210),
        );
    }
}

/// The picture as a texture: any layout and depth to RGBA8, scaled down
/// only if larger than the GPU allows; crisp pixels when magnified.
fn texture_of(ctx: &egui::Context, img: &Image) -> egui::TextureHandle {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let ch = img.layout().channels();
    let at = |i: usize| -> u8 {
        match img.pixels() {
            Pixels::U8(v) => v[i],
            Pixels::U16(v) => (v[i] >> 8) as u8,
        }
    };
    let mut rgba = Vec::with_capacity(w * h * 4);
    for p in 0..w * h {
        let b = p * ch;
        let px = match img.layout() {
            ColorLayout::Gray => [at(b), at(b), at(b), 255],
            ColorLayout::GrayAlpha => [at(b), at(b), at(b), at(b + 1)],
            ColorLayout::Rgb => [at(b), at(b + 1), at(b + 2), 255],
            ColorLayout::Rgba => [at(b), at(b + 1), at(b + 2), at(b + 3)],
        };
        rgba.extend_from_slice(&px);
    }
    let max = ctx.input(|i| i.max_texture_side).max(256);
    let mut size = [w, h];
    if w > max || h > max {
        let s = max as f64 / w.max(h) as f64;
        let (nw, nh) = (
            ((w as f64 * s) as u32).max(1),
            ((h as f64 * s) as u32).max(1),
        );
        if let Some(buf) = image::RgbaImage::from_raw(w as u32, h as u32, rgba.clone()) {
            rgba = image::imageops::resize(&buf, nw, nh, image::imageops::FilterType::Triangle)
                .into_raw();
            size = [nw as usize, nh as usize];
        }
    }
    let colour = egui::ColorImage::from_rgba_unmultiplied(size, &rgba);
    let options = egui::TextureOptions {
        magnification: egui::TextureFilter::Nearest,
        minification: egui::TextureFilter::Linear,
        ..Default::default()
    };
    ctx.load_texture("picture", colour, options)
}

impl RestyleApp {
    /// One frame of the whole window (what eframe and the tests call).
    pub fn frame(&mut self, ui: &mut egui::Ui) {
        let ctx = &ui.ctx().clone();
        self.poll_job(ctx);
        // Files dropped on the window: images open, curves, SVG and
        // pipelines load.
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_owned())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for p in dropped {
            let ext = p
                .extension()
                .and_then(|x| x.to_str())
                .unwrap_or_default()
                .to_ascii_lowercase();
            match ext.as_str() {
                "json" => self.load_curves(&p),
                "svg" => self.import_svg(&p),
                "toml" => self.load_pipeline(&p),
                _ => self.open_image(ctx, &p),
            }
        }
        self.shortcuts(ctx);
        if ctx.input(|i| i.viewport().close_requested()) && self.is_dirty() && !self.allow_quit {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.confirm_quit = true;
        }
        if let Some(r) = ctx.input(|i| i.viewport().inner_rect) {
            self.settings.window = Some([r.width(), r.height()]);
        }
        let width = self.settings.panel_width.unwrap_or(360.0);
        let panel = egui::Panel::left("side")
            .default_size(width)
            .resizable(true)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.side_panel(ctx, ui));
            });
        let w = panel.response.rect.width();
        if (w - width).abs() > 2.0 {
            self.settings.panel_width = Some(w);
        }
        egui::Panel::bottom("status").show(ui, |ui| self.status_line(ui));
        egui::CentralPanel::no_frame().show(ui, |ui| self.canvas_ui(ui));
        if let Some(mut c) = self.chooser.take() {
            match c.show(ctx) {
                None => self.chooser = Some(c),
                Some(Some(path)) => self.chosen(ctx, c.purpose, path),
                Some(None) => self.quit_after_save = false,
            }
        }
        if self.confirm_quit {
            egui::Modal::new(egui::Id::unique("quit")).show(ctx, |ui| {
                ui.heading("Unsaved changes");
                ui.label("The curves were edited since they were last saved.");
                ui.horizontal(|ui| {
                    if ui.button("Save…").clicked() {
                        self.confirm_quit = false;
                        self.quit_after_save = true;
                        self.choose(FilePurpose::SaveCurves);
                    }
                    if ui.button("Quit without saving").clicked() {
                        self.confirm_quit = false;
                        self.allow_quit = true;
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    if ui.button("Cancel").clicked() {
                        self.confirm_quit = false;
                    }
                });
            });
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let typing = ctx.memory(|m| m.focused().is_some());
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let redo_y = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
        let save = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
        let open = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
        if ctx.input_mut(|i| i.consume_shortcut(&redo) || i.consume_shortcut(&redo_y)) {
            self.redo();
        } else if ctx.input_mut(|i| i.consume_shortcut(&undo)) {
            self.undo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&save)) {
            match self.curves_path.clone() {
                Some(p) => {
                    self.save_curves(&p);
                }
                None => self.choose(FilePurpose::SaveCurves),
            }
        }
        if ctx.input_mut(|i| i.consume_shortcut(&open)) {
            self.choose(FilePurpose::OpenImage);
        }
        if typing {
            return;
        }
        let (del, fit, one, before, enter, esc) = ctx.input(|i| {
            (
                i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace),
                i.key_pressed(Key::F),
                i.key_pressed(Key::Num1),
                i.key_pressed(Key::B),
                i.key_pressed(Key::Enter),
                i.key_pressed(Key::Escape),
            )
        });
        if del && let Some(s) = self.selected {
            self.record();
            self.state.curves.remove(s);
            self.selected = None;
            self.edited();
        }
        if fit {
            self.view = None;
        }
        if one && let Some(v) = self.view {
            self.view = Some(v.actual_size(self.canvas));
        }
        if before {
            self.show = if self.show == Show::Before {
                Show::Edit
            } else {
                Show::Before
            };
        }
        if enter {
            self.render(ctx);
        }
        if esc {
            if let Some(j) = &self.job {
                j.cancel();
            }
            self.selected = None;
            self.add_mode = false;
        }
    }
}

impl eframe::App for RestyleApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame(ui);
    }

    fn on_exit(&mut self) {
        self.save_settings();
    }
}

/// Where a file dialog opens: the picture's folder, made absolute (a
/// picture opened by a bare relative name, `restyle gui car.png`, has an
/// empty parent, which the dialog could not list), else the working
/// folder.
fn start_dir(picture: Option<&Path>) -> PathBuf {
    picture
        .and_then(|p| std::path::absolute(p).ok())
        .and_then(|p| p.parent().map(Path::to_owned))
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_else(|| PathBuf::from("."))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dialog_opens_in_a_folder_it_can_list() {
        let cwd = std::env::current_dir().unwrap();
        assert_eq!(start_dir(Some(Path::new("car.png"))), cwd);
        assert_eq!(start_dir(Some(Path::new("a/car.png"))), cwd.join("a"));
        assert_eq!(
            start_dir(Some(Path::new("/x/car.png"))),
            PathBuf::from("/x")
        );
        assert_eq!(start_dir(None), cwd);
    }
}
