//! Declared extra inputs of filters (`sketch=FILE sketch_curves=FILE`):
//! which files a step was given, checked against its descriptor before any
//! work, and read with the same limits and checks as the main input.
//!
//! A filter's descriptor lists its inputs ([`restyle_sdk::InputSpec`]); the
//! host reads them and hands each step its own in `doc.aux`, so plugins
//! never open files.

use std::path::{Path, PathBuf};

use restyle_sdk::descriptor::Requirement;
use restyle_sdk::{AuxInput, FilterDescriptor};

use crate::curves_file::read_curves;
use crate::error::{Error, Result};
use crate::imageio::read_image;

/// The files given for one declared input.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InputFiles {
    /// The image (`ID=FILE`).
    pub image: Option<PathBuf>,
    /// Its curves (`ID_curves=FILE`).
    pub curves: Option<PathBuf>,
}

/// The inputs given to one step, by input id, in the order first given.
pub type GivenInputs = Vec<(String, InputFiles)>;

/// Record `key=path` if `key` names one of `desc`'s inputs (or its curves).
/// Returns false when it does not (the key is then a parameter). A second
/// value for the same key replaces the first (the command line overrides
/// a pipeline file).
pub fn give(desc: &FilterDescriptor, given: &mut GivenInputs, key: &str, path: &Path) -> bool {
    let Some((spec, is_curves)) = desc.find_input(key) else {
        return false;
    };
    let at = match given.iter().position(|(id, _)| *id == spec.id) {
        Some(i) => i,
        None => {
            given.push((spec.id.clone(), InputFiles::default()));
            given.len() - 1
        }
    };
    let slot = &mut given[at].1;
    if is_curves {
        slot.curves = Some(path.to_owned());
    } else {
        slot.image = Some(path.to_owned());
    }
    true
}

/// Check what a step was given against what its filter declares: every
/// required input and required curves present, no curves without their
/// image. The message names the key to add.
pub fn check(desc: &FilterDescriptor, given: &GivenInputs) -> std::result::Result<(), String> {
    for spec in &desc.inputs {
        let files = given.iter().find(|(id, _)| *id == spec.id).map(|(_, f)| f);
        let image = files.and_then(|f| f.image.as_ref());
        let curves = files.and_then(|f| f.curves.as_ref());
        if let Some(c) = curves
            && image.is_none()
        {
            return Err(format!(
                "{} was given ({}) but not the image \"{}\" it belongs to: give {}=FILE",
                spec.curves_key(),
                c.display(),
                spec.id,
                spec.id
            ));
        }
        if spec.required && image.is_none() {
            return Err(format!(
                "filter \"{}\" needs the input \"{}\" ({}): give {}=FILE{}",
                desc.id,
                spec.id,
                spec.label,
                spec.id,
                match spec.curves {
                    Requirement::Required => format!(" {}=FILE", spec.curves_key()),
                    _ => String::new(),
                }
            ));
        }
        if image.is_some() && curves.is_none() && spec.curves == Requirement::Required {
            return Err(format!(
                "filter \"{}\": the input \"{}\" needs its curves: give {}=FILE",
                desc.id,
                spec.id,
                spec.curves_key()
            ));
        }
    }
    Ok(())
}

/// Every file named, for the outputs-never-overwrite-inputs check.
pub fn paths(given: &GivenInputs) -> impl Iterator<Item = &Path> {
    given
        .iter()
        .flat_map(|(_, f)| f.image.iter().chain(f.curves.iter()))
        .map(PathBuf::as_path)
}

/// Read one step's inputs: each image with the main input's decoding
/// limits, each curves file with its checks, and the curves checked against
/// their own image (the limits on counts and coordinates, and no curve lying
/// wholly outside it: such a file was made for another picture).
pub fn load(given: &GivenInputs) -> Result<Vec<(String, AuxInput)>> {
    let mut out = Vec::new();
    for (id, files) in given {
        let Some(image_path) = &files.image else {
            continue;
        };
        let image = read_image(image_path)?;
        let (mut curves, mut meta) = (Vec::new(), serde_json::Map::new());
        if let Some(c) = &files.curves {
            let file = read_curves(c)?;
            let (w, h) = (image.width(), image.height());
            let mismatch = |message: String| Error::Curves {
                path: c.clone(),
                message,
            };
            restyle_sdk::curves::check_limits(&file.curves, w, h).map_err(&mismatch)?;
            if let Some(outside) = file.curves.iter().find(|c| {
                !c.target_or_source()
                    .bounding_box()
                    .meets_image(w as f64, h as f64)
            }) {
                return Err(mismatch(format!(
                    "curve \"{}\" lies wholly outside {} ({w}×{h}): these curves do not \
                     belong to that image",
                    outside.id,
                    image_path.display()
                )));
            }
            curves = file.curves;
            meta = file.meta;
        }
        out.push((
            id.clone(),
            AuxInput {
                image: Some(image),
                curves,
                meta,
            },
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use restyle_sdk::InputSpec;

    fn desc() -> FilterDescriptor {
        FilterDescriptor::new("s", "S", "")
            .input(InputSpec::new("sketch", "Sketch").curves(Requirement::Required))
    }

    #[test]
    fn keys_route_to_image_and_curves_and_checks_name_the_missing_key() {
        let d = desc();
        let mut g = GivenInputs::new();
        assert!(!give(&d, &mut g, "fit", Path::new("x")));
        assert!(check(&d, &g).unwrap_err().contains("sketch=FILE"));
        assert!(give(&d, &mut g, "sketch_curves", Path::new("c.json")));
        assert!(check(&d, &g).unwrap_err().contains("not the image"));
        assert!(give(&d, &mut g, "sketch", Path::new("s.png")));
        assert_eq!(g.len(), 1);
        assert!(check(&d, &g).is_ok());
        assert_eq!(paths(&g).count(), 2);
    }
}
