//! The document that flows through a filter chain: pixels, curves, aux, meta.

use serde_json::{Map, Value};

use crate::curves::{Curve, CurvesFile};
use crate::image::Image;

/// A named extra input (a second image and its curves, for sketch rendering).
#[derive(Clone, Debug, PartialEq)]
pub struct AuxInput {
    /// The aux image, if any.
    pub image: Option<Image>,
    /// Its curves.
    pub curves: Vec<Curve>,
    /// The meta of its curves file (`detect`'s wheels, ...), as read.
    pub meta: Map<String, Value>,
}

/// What a filter receives and returns: GIMP-like, a document in, a document out.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// The pixels.
    pub image: Image,
    /// Labelled curves with source and target shapes.
    pub curves: Vec<Curve>,
    /// Free key/values filters report (template id, scores, folds, ...).
    pub meta: Map<String, Value>,
    /// Named extra inputs.
    pub aux: Vec<(String, AuxInput)>,
    /// Top-level fields of the curves file this version does not know.
    pub extra: Map<String, Value>,
}

impl Document {
    /// A document holding just an image.
    pub fn new(image: Image) -> Self {
        Self {
            image,
            curves: Vec::new(),
            meta: Map::new(),
            aux: Vec::new(),
            extra: Map::new(),
        }
    }

    /// Attach curves, meta and unknown fields from a curves file.
    pub fn with_curves_file(mut self, file: CurvesFile) -> Self {
        self.curves = file.curves;
        self.meta = file.meta;
        self.extra = file.extra;
        self
    }

    /// The curves file view of this document (what `--save-curves` writes).
    pub fn curves_file(&self) -> CurvesFile {
        CurvesFile {
            curves: self.curves.clone(),
            meta: self.meta.clone(),
            extra: self.extra.clone(),
        }
    }

    /// The curve with this id.
    pub fn curve(&self, id: &str) -> Option<&Curve> {
        self.curves.iter().find(|c| c.id == id)
    }

    /// The aux input with this name.
    pub fn aux(&self, name: &str) -> Option<&AuxInput> {
        self.aux.iter().find(|(n, _)| n == name).map(|(_, a)| a)
    }

    /// Hand the host an extra image to write (a debug image of a stage):
    /// the host writes it with the job's other outputs, through a temp file
    /// and a rename, only when every step worked, and never over an input.
    /// Plugins do not write files themselves.
    pub fn add_output_image(&mut self, path: &std::path::Path, image: Image) {
        self.aux.push((
            format!("{OUTPUT_PREFIX}{}", path.display()),
            AuxInput {
                image: Some(image),
                curves: Vec::new(),
                meta: Map::new(),
            },
        ));
    }

    /// The extra images a filter asked the host to write, with their paths.
    pub fn output_images(&self) -> impl Iterator<Item = (std::path::PathBuf, &Image)> {
        self.aux.iter().filter_map(|(n, a)| {
            let path = n.strip_prefix(OUTPUT_PREFIX)?;
            Some((std::path::PathBuf::from(path), a.image.as_ref()?))
        })
    }
}

/// How a returned aux entry names an image for the host to write
/// ([`Document::add_output_image`]).
pub const OUTPUT_PREFIX: &str = "output-file:";
