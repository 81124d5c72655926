//! The ABI boundary: the only types that cross between host and plugin.
//!
//! Everything here is `#[repr(C)]` + `StableAbi`, so abi_stable checks the
//! layout when a plugin loads. Pixels cross as raw buffers; curves, meta,
//! descriptors and parameters cross as JSON text, which is how they grow
//! without breaking (see docs/abi-policy.md). The root module is a prefix
//! type: fields appended later read as absent from older plugins.
#![allow(unsafe_code)]
// abi_stable's derives and the module header need it; nothing else does.
// `#[sabi_trait]` expands to an impl the compiler flags as non-local (harmless).
#![allow(non_local_definitions)]

use abi_stable::{
    StableAbi, declare_root_module_statics,
    library::RootModule,
    package_version_strings, sabi_trait,
    sabi_types::VersionStrings,
    std_types::{ROption, RResult, RStr, RString, RVec},
};

use crate::curves::CurvesFile;
use crate::document::{AuxInput, Document};
use crate::image::{ColorLayout, Image, Pixels};

/// The Restyle ABI version. Bumped when the meaning of an existing root
/// module field changes; the host refuses plugins built for another one.
pub const ABI_VERSION: u32 = 1;

/// Name of the symbol every plugin library exports (abi_stable's mangling
/// of its root-module loader; checked against abi_stable in a test).
pub const ROOT_MODULE_SYMBOL: &str = "_1as_0lib_1header_0root_bmodule_bloader";

/// Channel layout across the ABI.
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiLayout {
    /// One channel.
    Gray,
    /// Gray plus alpha.
    GrayAlpha,
    /// RGB.
    Rgb,
    /// RGBA.
    Rgba,
}

/// Samples across the ABI.
#[repr(u8)]
#[derive(StableAbi, Debug)]
pub enum FfiPixels {
    /// 8-bit samples.
    U8(RVec<u8>),
    /// 16-bit samples.
    U16(RVec<u16>),
}

/// An image across the ABI.
#[repr(C)]
#[derive(StableAbi, Debug)]
pub struct FfiImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples from one row's start to the next (≥ width × channels).
    pub stride: u64,
    /// Channel layout.
    pub layout: FfiLayout,
    /// The samples.
    pub pixels: FfiPixels,
}

/// A named aux input across the ABI.
#[repr(C)]
#[derive(StableAbi, Debug)]
pub struct FfiAux {
    /// Its name.
    pub name: RString,
    /// Its image, if any.
    pub image: ROption<FfiImage>,
    /// Its curves as a curves-file JSON object.
    pub curves_json: RString,
}

/// A document across the ABI.
#[repr(C)]
#[derive(StableAbi, Debug)]
pub struct FfiDocument {
    /// The pixels.
    pub image: FfiImage,
    /// Curves, meta and unknown fields: the curves file format, as JSON.
    pub annotations_json: RString,
    /// Aux inputs.
    pub aux: RVec<FfiAux>,
}

/// Services the host offers a running filter. Implementations are `Sync`:
/// a filter may call them from worker threads.
#[sabi_trait]
pub trait HostApi: Sync {
    /// Report progress in `0..=1` with a short message.
    fn progress(&self, fraction: f32, message: RStr<'_>);
    /// Whether the user asked to stop; filters poll this and return early.
    fn cancelled(&self) -> bool;
    /// A log line: 0 error, 1 warning, 2 info, 3 debug.
    #[sabi(last_prefix_field)]
    fn log(&self, level: u8, message: RStr<'_>);
}

/// Forward-map values at the nodes of a rectilinear mesh, across the ABI.
#[repr(C)]
#[derive(StableAbi, Debug)]
pub struct FfiNodeMap {
    /// Column positions.
    pub xs: RVec<f64>,
    /// Row positions.
    pub ys: RVec<f64>,
    /// Mapped position of node `j * xs.len() + i`, as x, y pairs.
    pub values: RVec<f64>,
}

/// A preview map session a plugin keeps for the host: factored once for
/// the source curves, then updated for each new set of targets.
#[sabi_trait]
pub trait MapSession: Send + Sync {
    /// The forward map for new targets: `curves_json` is a JSON array of
    /// curves (the curves-file form) whose `target`s are the new shapes.
    #[sabi(last_prefix_field)]
    fn update(&self, curves_json: RStr<'_>) -> RResult<FfiNodeMap, RString>;
}

/// An owned map session across the ABI.
pub type MapSessionBox = MapSession_TO<'static, abi_stable::std_types::RBox<()>>;

/// The host services as passed to a plugin call.
pub type HostRef<'a> = HostApi_TO<'a, abi_stable::sabi_types::RRef<'a, ()>>;

/// Wrap a host implementation for passing across the ABI.
pub fn host_ref<T: HostApi>(host: &T) -> HostRef<'_> {
    HostApi_TO::from_ptr(host, abi_stable::sabi_trait::TD_Opaque)
}

/// The root module every plugin library exports, one per library.
#[repr(C)]
#[derive(StableAbi)]
#[sabi(kind(Prefix(prefix_ref = PluginModRef)))]
pub struct PluginMod {
    /// [`ABI_VERSION`] the plugin was built with.
    pub abi_version: u32,
    /// The plugin crate's name.
    pub name: RStr<'static>,
    /// The plugin crate's version.
    pub version: RStr<'static>,
    /// Its filters' descriptors, as a JSON array.
    pub describe: extern "C" fn() -> RResult<RString, RString>,
    /// Run one of its filters on a document with JSON parameters.
    #[sabi(last_prefix_field)]
    pub apply: extern "C" fn(
        filter: RStr<'_>,
        doc: FfiDocument,
        params_json: RStr<'_>,
        host: HostRef<'_>,
    ) -> RResult<FfiDocument, RString>,
    /// Open a preview map session for filter `filter` (appended in sdk
    /// 0.1; reads as absent from libraries that predate it).
    /// `request_json`: `{"width", "height", "curves", "params"}`.
    pub open_map:
        extern "C" fn(filter: RStr<'_>, request_json: RStr<'_>) -> RResult<MapSessionBox, RString>,
}

impl RootModule for PluginModRef {
    declare_root_module_statics! {PluginModRef}
    const BASE_NAME: &'static str = "restyle_plugin";
    const NAME: &'static str = "restyle_plugin";
    const VERSION_STRINGS: VersionStrings = package_version_strings!();
}

impl From<ColorLayout> for FfiLayout {
    fn from(l: ColorLayout) -> Self {
        match l {
            ColorLayout::Gray => FfiLayout::Gray,
            ColorLayout::GrayAlpha => FfiLayout::GrayAlpha,
            ColorLayout::Rgb => FfiLayout::Rgb,
            ColorLayout::Rgba => FfiLayout::Rgba,
        }
    }
}

impl From<FfiLayout> for ColorLayout {
    fn from(l: FfiLayout) -> Self {
        match l {
            FfiLayout::Gray => ColorLayout::Gray,
            FfiLayout::GrayAlpha => ColorLayout::GrayAlpha,
            FfiLayout::Rgb => ColorLayout::Rgb,
            FfiLayout::Rgba => ColorLayout::Rgba,
        }
    }
}

impl From<Image> for FfiImage {
    fn from(img: Image) -> Self {
        let (width, height, layout, pixels) = img.into_parts();
        FfiImage {
            width,
            height,
            stride: (width as usize * layout.channels()) as u64,
            layout: layout.into(),
            pixels: match pixels {
                Pixels::U8(v) => FfiPixels::U8(v.into()),
                Pixels::U16(v) => FfiPixels::U16(v.into()),
            },
        }
    }
}

fn unpad<T: Copy>(v: Vec<T>, row: usize, stride: usize, height: usize) -> Result<Vec<T>, String> {
    if stride < row {
        return Err(format!(
            "row stride {stride} is shorter than a row ({row} samples)"
        ));
    }
    let needed = if height == 0 {
        0
    } else {
        stride * (height - 1) + row
    };
    if v.len() < needed {
        return Err(format!("buffer has {} samples, needs {needed}", v.len()));
    }
    if stride == row {
        let mut v = v;
        v.truncate(row * height);
        return Ok(v);
    }
    Ok((0..height)
        .flat_map(|y| v[y * stride..y * stride + row].iter().copied())
        .collect())
}

impl TryFrom<FfiImage> for Image {
    type Error = String;
    fn try_from(f: FfiImage) -> Result<Self, String> {
        let layout: ColorLayout = f.layout.into();
        let row = f.width as usize * layout.channels();
        let (stride, h) = (f.stride as usize, f.height as usize);
        let pixels = match f.pixels {
            FfiPixels::U8(v) => Pixels::U8(unpad(v.into_vec(), row, stride, h)?),
            FfiPixels::U16(v) => Pixels::U16(unpad(v.into_vec(), row, stride, h)?),
        };
        Image::new(f.width, f.height, layout, pixels).map_err(|e| e.to_string())
    }
}

impl From<Document> for FfiDocument {
    fn from(doc: Document) -> Self {
        let annotations = CurvesFile {
            curves: doc.curves,
            meta: doc.meta,
            extra: doc.extra,
        };
        FfiDocument {
            image: doc.image.into(),
            annotations_json: serde_json::to_string(&annotations)
                .expect("curves always serialise")
                .into(),
            aux: doc
                .aux
                .into_iter()
                .map(|(name, a)| FfiAux {
                    name: name.into(),
                    image: a.image.map(FfiImage::from).into(),
                    curves_json: serde_json::to_string(&CurvesFile {
                        curves: a.curves,
                        meta: a.meta,
                        ..Default::default()
                    })
                    .expect("curves always serialise")
                    .into(),
                })
                .collect(),
        }
    }
}

impl TryFrom<FfiDocument> for Document {
    type Error = String;
    fn try_from(f: FfiDocument) -> Result<Self, String> {
        let image = Image::try_from(f.image).map_err(|e| format!("image: {e}"))?;
        let ann = CurvesFile::from_json(&f.annotations_json).map_err(|e| format!("curves: {e}"))?;
        let mut aux = Vec::new();
        for a in f.aux {
            let name = a.name.into_string();
            let image = match a.image.into_option() {
                Some(i) => Some(Image::try_from(i).map_err(|e| format!("aux \"{name}\": {e}"))?),
                None => None,
            };
            let file = CurvesFile::from_json(&a.curves_json)
                .map_err(|e| format!("aux \"{name}\" curves: {e}"))?;
            aux.push((
                name,
                AuxInput {
                    image,
                    curves: file.curves,
                    meta: file.meta,
                },
            ));
        }
        crate::curves::check_limits(&ann.curves, image.width(), image.height())
            .map_err(|e| format!("curves: {e}"))?;
        let mut doc = Document::new(image).with_curves_file(ann);
        doc.aux = aux;
        Ok(doc)
    }
}

/// Turn an abi_stable load error's layout dump into the few lines that say
/// what mismatched ("incompatible type size Expected: 56 Found: 48").
pub fn summarize_load_error(full: &str) -> String {
    const KEYS: [&str; 8] = [
        "incompatible",
        "mismatched",
        "too many",
        "too few",
        "Expected",
        "Found",
        "version",
        "missing",
    ];
    let mut picked: Vec<&str> = Vec::new();
    for line in full.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if KEYS.iter().any(|k| line.contains(k)) && !picked.contains(&line) {
            picked.push(line);
        }
        if picked.len() == 6 {
            break;
        }
    }
    if picked.is_empty() {
        full.lines().take(3).collect::<Vec<_>>().join(" ")
    } else {
        picked.join("; ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_module_symbol_matches_abi_stable() {
        assert_eq!(
            ROOT_MODULE_SYMBOL,
            abi_stable_shared::mangled_root_module_loader_name()
        );
    }

    #[test]
    fn padded_image_is_repacked() {
        let f = FfiImage {
            width: 2,
            height: 2,
            stride: 3,
            layout: FfiLayout::Gray,
            pixels: FfiPixels::U8(vec![1, 2, 99, 3, 4].into()),
        };
        let img = Image::try_from(f).unwrap();
        assert_eq!(img.pixels(), &Pixels::U8(vec![1, 2, 3, 4]));
    }

    #[test]
    fn short_buffer_is_an_error() {
        let f = FfiImage {
            width: 2,
            height: 2,
            stride: 6,
            layout: FfiLayout::Rgb,
            pixels: FfiPixels::U16(vec![0; 5].into()),
        };
        assert!(Image::try_from(f).unwrap_err().contains("needs 12"));
    }

    #[test]
    fn document_round_trip() {
        let img = Image::blank(3, 2, ColorLayout::Rgba, 16);
        let json = r#"{"curves":[{"id":"a","source":[[0,0],[1,1],[2,2],[3,3]],"x-new":1}],
                       "meta":{"k":[1,2]},"future":true}"#;
        let mut doc = Document::new(img).with_curves_file(CurvesFile::from_json(json).unwrap());
        doc.aux.push((
            "sketch".into(),
            AuxInput {
                image: Some(Image::blank(1, 1, ColorLayout::Gray, 8)),
                curves: vec![],
                meta: serde_json::from_str(r#"{"wheels":[1]}"#).unwrap(),
            },
        ));
        let back = Document::try_from(FfiDocument::from(doc.clone())).unwrap();
        assert_eq!(back, doc);
    }

    #[test]
    fn load_error_summary_keeps_decisive_lines() {
        let dump =
            "Error in layout\n  blah\n  incompatible type size\n  Expected: 56\n  Found: 48\n";
        let s = summarize_load_error(dump);
        assert!(
            s.contains("incompatible type size") && s.contains("Expected: 56"),
            "{s}"
        );
    }
}
