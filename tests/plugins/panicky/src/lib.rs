//! Test fixture: a plugin whose filter panics, to prove the host survives.
//!
//! `test.panic` panics when the image's first sample is at full scale (a
//! white top-left pixel) or when `always=true`; otherwise it returns the
//! document unchanged.

use restyle_sdk::{Document, Error, FilterDescriptor, Host, ParamSpec, Params, Pixels, Plugin};

/// The fixture plugin.
#[derive(Default)]
pub struct Panicky;

impl Plugin for Panicky {
    fn filters(&self) -> Vec<FilterDescriptor> {
        vec![
            FilterDescriptor::new(
                "test.panic",
                "Panic on white",
                "Panics when the top-left sample is at full scale (test fixture).",
            )
            .param(ParamSpec::bool("always", "Always panic", false)),
        ]
    }

    fn apply(
        &self,
        _filter: &str,
        doc: Document,
        params: &Params,
        _host: &Host<'_>,
    ) -> Result<Document, Error> {
        let white = match doc.image.pixels() {
            Pixels::U8(v) => v.first() == Some(&u8::MAX),
            Pixels::U16(v) => v.first() == Some(&u16::MAX),
        };
        if white || params.bool("always") == Some(true) {
            panic!("test.panic was asked to panic");
        }
        Ok(doc)
    }
}

restyle_sdk::export_plugin!(Panicky);
