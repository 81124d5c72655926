//! A file chooser drawn by the window itself: works on every desktop and
//! under Xvfb, needs no portal, and is driven like the rest of the window.

use std::path::{Path, PathBuf};

/// What the chooser is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Purpose {
    /// An image to edit.
    OpenImage,
    /// A curves file (JSON) to load.
    OpenCurves,
    /// Where to save the curves (JSON).
    SaveCurves,
    /// Where to export the curves as SVG.
    ExportSvg,
    /// An SVG to import curves from.
    ImportSvg,
    /// Where to export the result image.
    ExportImage,
    /// A pipeline file to load.
    OpenPipeline,
    /// Where to save the chain as a pipeline file.
    SavePipeline,
    /// A file for a filter's file parameter.
    Parameter,
}

impl Purpose {
    /// Window title.
    pub fn title(self) -> &'static str {
        match self {
            Purpose::OpenImage => "Open image",
            Purpose::OpenCurves => "Load curves",
            Purpose::SaveCurves => "Save curves",
            Purpose::ExportSvg => "Export curves as SVG",
            Purpose::ImportSvg => "Import curves from SVG",
            Purpose::ExportImage => "Export image",
            Purpose::OpenPipeline => "Load chain",
            Purpose::SavePipeline => "Save chain",
            Purpose::Parameter => "Choose a file",
        }
    }

    /// Whether a new file name may be typed.
    pub fn saves(self) -> bool {
        matches!(
            self,
            Purpose::SaveCurves | Purpose::ExportSvg | Purpose::ExportImage | Purpose::SavePipeline
        )
    }

    /// File name endings shown.
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            Purpose::OpenImage | Purpose::ExportImage => {
                &["png", "jpg", "jpeg", "tif", "tiff", "webp"]
            }
            Purpose::OpenCurves | Purpose::SaveCurves => &["json"],
            Purpose::ExportSvg | Purpose::ImportSvg => &["svg"],
            Purpose::OpenPipeline | Purpose::SavePipeline => &["toml"],
            Purpose::Parameter => &[],
        }
    }
}

/// An open chooser.
#[derive(Clone, Debug)]
pub struct Chooser {
    /// What for.
    pub purpose: Purpose,
    /// The folder shown.
    pub dir: PathBuf,
    /// The file name typed or clicked.
    pub name: String,
    entries: Vec<(String, bool)>,
    error: Option<String>,
}

impl Chooser {
    /// A chooser in `dir`, `name` proposed.
    pub fn new(purpose: Purpose, dir: PathBuf, name: String) -> Self {
        let mut c = Self {
            purpose,
            dir,
            name,
            entries: Vec::new(),
            error: None,
        };
        c.refresh();
        c
    }

    fn refresh(&mut self) {
        self.entries.clear();
        self.error = None;
        match std::fs::read_dir(&self.dir) {
            Err(e) => self.error = Some(format!("{}: {e}", self.dir.display())),
            Ok(rd) => {
                let exts = self.purpose.extensions();
                for e in rd.filter_map(|e| e.ok()) {
                    let name = e.file_name().to_string_lossy().into_owned();
                    if name.starts_with('.') {
                        continue;
                    }
                    let is_dir = e.path().is_dir();
                    let shown = is_dir
                        || exts.is_empty()
                        || Path::new(&name)
                            .extension()
                            .and_then(|x| x.to_str())
                            .is_some_and(|x| exts.contains(&x.to_ascii_lowercase().as_str()));
                    if shown {
                        self.entries.push((name, is_dir));
                    }
                }
                self.entries.sort_by(|a, b| {
                    b.1.cmp(&a.1)
                        .then_with(|| a.0.to_lowercase().cmp(&b.0.to_lowercase()))
                });
            }
        }
    }

    /// Draw it; `Some(Some(path))` when chosen, `Some(None)` when cancelled.
    pub fn show(&mut self, ctx: &egui::Context) -> Option<Option<PathBuf>> {
        let mut out = None;
        let mut open = true;
        egui::Window::new(self.purpose.title())
            .collapsible(false)
            .resizable(true)
            .default_size([520.0, 420.0])
            .open(&mut open)
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Up").on_hover_text("Parent folder").clicked()
                        && let Some(p) = self.dir.parent()
                    {
                        self.dir = p.to_owned();
                        self.refresh();
                    }
                    let mut d = self.dir.display().to_string();
                    if ui.text_edit_singleline(&mut d).lost_focus() && Path::new(&d).is_dir() {
                        self.dir = PathBuf::from(d);
                        self.refresh();
                    }
                });
                if let Some(e) = &self.error {
                    ui.colored_label(ui.visuals().error_fg_color, e);
                }
                let mut enter: Option<PathBuf> = None;
                egui::ScrollArea::vertical()
                    .max_height(280.0)
                    .show(ui, |ui| {
                        for (name, is_dir) in &self.entries {
                            let text = if *is_dir {
                                format!("{name}/")
                            } else {
                                name.clone()
                            };
                            let r = ui.selectable_label(self.name == *name, text);
                            if r.clicked() {
                                if *is_dir {
                                    enter = Some(self.dir.join(name));
                                } else {
                                    self.name = name.clone();
                                }
                            }
                            if r.double_clicked() && !*is_dir {
                                out = Some(Some(self.dir.join(name)));
                            }
                        }
                    });
                if let Some(d) = enter {
                    self.dir = d;
                    self.refresh();
                }
                ui.horizontal(|ui| {
                    ui.label("Name:");
                    let r = ui.text_edit_singleline(&mut self.name);
                    let ok = ui.button(if self.purpose.saves() { "Save" } else { "Open" });
                    let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
                    if (ok.clicked() || enter) && !self.name.is_empty() {
                        out = Some(Some(self.dir.join(&self.name)));
                    }
                    if ui.button("Cancel").clicked() {
                        out = Some(None);
                    }
                });
            });
        if !open {
            out = Some(None);
        }
        out
    }
}
