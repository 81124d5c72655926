//! Test fixture: a plugin that declares an ABI version other than the
//! host's, as one built against an older restyle-sdk would. The host must
//! refuse it with a message naming the file and the plugin.

use restyle_sdk::{Document, Error, FilterDescriptor, Host, Params, Plugin};

/// The fixture plugin.
#[derive(Default)]
pub struct OldAbi;

impl Plugin for OldAbi {
    fn filters(&self) -> Vec<FilterDescriptor> {
        vec![FilterDescriptor::new(
            "test.old",
            "Old ABI",
            "Never loads (test fixture).",
        )]
    }

    fn apply(
        &self,
        _filter: &str,
        doc: Document,
        _params: &Params,
        _host: &Host<'_>,
    ) -> Result<Document, Error> {
        Ok(doc)
    }
}

restyle_sdk::__export_plugin_with_abi!(OldAbi, restyle_sdk::ABI_VERSION - 1);
