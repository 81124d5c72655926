//! The plugin author's side: a plain Rust trait, host services, and the
//! export macro that turns an implementation into a loadable library.

use std::panic::{AssertUnwindSafe, catch_unwind};

use abi_stable::std_types::{RResult, RStr, RString};

use crate::curves::Curve;
use crate::descriptor::{FilterDescriptor, Params};
use crate::document::Document;
use crate::ffi::{FfiDocument, HostRef};
use crate::geometry::Point;

/// Any error a filter returns; its text reaches the user.
pub type Error = Box<dyn std::error::Error + Send + Sync>;

/// What a plugin library implements. One value serves every call, possibly
/// from several threads at once (batch runs files in parallel).
pub trait Plugin: Send + Sync + 'static {
    /// Descriptors of the filters this library offers.
    fn filters(&self) -> Vec<FilterDescriptor>;

    /// Run filter `filter` on `doc`. `params` holds every parameter of the
    /// descriptor, already checked against its ranges by the host.
    fn apply(
        &self,
        filter: &str,
        doc: Document,
        params: &Params,
        host: &Host<'_>,
    ) -> Result<Document, Error>;

    /// A preview map service for filter `filter` on a `width × height`
    /// image with these (source) curves, if the filter offers one. The
    /// default offers none.
    fn open_map(
        &self,
        filter: &str,
        width: u32,
        height: u32,
        curves: &[Curve],
        params: &Params,
    ) -> Result<Box<dyn MapService>, Error> {
        let _ = (width, height, curves, params);
        Err(format!("filter \"{filter}\" offers no preview map").into())
    }
}

/// Mesh node positions and where a map sends them.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeValues {
    /// Column positions.
    pub xs: Vec<f64>,
    /// Row positions.
    pub ys: Vec<f64>,
    /// Mapped position of node `j * xs.len() + i`.
    pub values: Vec<Point>,
}

/// A live preview map: source curves fixed at opening, targets streamed.
pub trait MapService: Send + Sync {
    /// The forward map for these curves' current targets.
    fn update(&self, curves: &[Curve]) -> Result<NodeValues, Error>;
}

/// Log levels of [`Host::log`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Level {
    /// Something failed.
    Error = 0,
    /// Something the user should know.
    Warn = 1,
    /// Progress detail.
    Info = 2,
    /// For debugging.
    Debug = 3,
}

/// The host's services during one filter call: progress, cancellation, log.
pub struct Host<'a> {
    inner: Option<HostRef<'a>>,
}

/// Returned by [`Host::check_cancelled`] when the user asked to stop.
#[derive(Debug, thiserror::Error)]
#[error("cancelled")]
pub struct Cancelled;

impl Host<'static> {
    /// A host that ignores progress and logs and never cancels: for unit
    /// tests and benchmarks that call a plugin's Rust API directly.
    pub fn detached() -> Self {
        Host { inner: None }
    }
}

impl<'a> Host<'a> {
    /// Services reached through the ABI.
    pub fn from_ffi(inner: HostRef<'a>) -> Self {
        Host { inner: Some(inner) }
    }

    /// Report progress in `0..=1`.
    pub fn progress(&self, fraction: f32, message: &str) {
        if let Some(h) = &self.inner {
            h.progress(fraction.clamp(0.0, 1.0), RStr::from_str(message));
        }
    }

    /// Whether the user asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.inner.as_ref().is_some_and(|h| h.cancelled())
    }

    /// `Err(Cancelled)` once the user asked to stop: `host.check_cancelled()?`.
    pub fn check_cancelled(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            Err(Cancelled)
        } else {
            Ok(())
        }
    }

    /// A log line for the user.
    pub fn log(&self, level: Level, message: &str) {
        if let Some(h) = &self.inner {
            h.log(level as u8, RStr::from_str(message));
        }
    }

    /// A warning.
    pub fn warn(&self, message: &str) {
        self.log(Level::Warn, message);
    }

    /// An informational line.
    pub fn info(&self, message: &str) {
        self.log(Level::Info, message);
    }
}

/// Text of a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_owned()
    }
}

/// The entry points the export macro installs. Not for direct use.
#[doc(hidden)]
pub mod __private {
    use super::*;
    use crate::ffi::{FfiNodeMap, MapSession, MapSession_TO, MapSessionBox};
    pub use abi_stable;

    struct Session(Box<dyn MapService>);

    impl MapSession for Session {
        fn update(&self, curves_json: RStr<'_>) -> RResult<FfiNodeMap, RString> {
            let run = || -> Result<FfiNodeMap, String> {
                let curves: Vec<Curve> = serde_json::from_str(curves_json.as_str())
                    .map_err(|e| format!("bad curves from host: {e}"))?;
                crate::curves::validate_curves(&curves)?;
                let nv = self.0.update(&curves).map_err(|e| e.to_string())?;
                Ok(FfiNodeMap {
                    xs: nv.xs.into(),
                    ys: nv.ys.into(),
                    values: nv.values.iter().flat_map(|p| [p.x, p.y]).collect(),
                })
            };
            match catch_unwind(AssertUnwindSafe(run)) {
                Ok(Ok(m)) => RResult::ROk(m),
                Ok(Err(e)) => RResult::RErr(e.into()),
                Err(p) => RResult::RErr(format!("plugin panicked: {}", panic_text(&*p)).into()),
            }
        }
    }

    /// `open_map` entry point: every panic becomes an error.
    pub fn open_map(
        plugin: &dyn Plugin,
        filter: RStr<'_>,
        request_json: RStr<'_>,
    ) -> RResult<MapSessionBox, RString> {
        #[derive(serde::Deserialize)]
        struct Request {
            width: u32,
            height: u32,
            curves: Vec<Curve>,
            params: Params,
        }
        let run = || -> Result<MapSessionBox, String> {
            let r: Request = serde_json::from_str(request_json.as_str())
                .map_err(|e| format!("bad map request from host: {e}"))?;
            crate::curves::validate_curves(&r.curves)?;
            let service = plugin
                .open_map(filter.as_str(), r.width, r.height, &r.curves, &r.params)
                .map_err(|e| e.to_string())?;
            Ok(MapSession_TO::from_value(
                Session(service),
                abi_stable::sabi_trait::TD_Opaque,
            ))
        };
        match catch_unwind(AssertUnwindSafe(run)) {
            Ok(Ok(s)) => RResult::ROk(s),
            Ok(Err(e)) => RResult::RErr(e.into()),
            Err(p) => RResult::RErr(format!("plugin panicked: {}", panic_text(&*p)).into()),
        }
    }

    /// `describe` entry point: every panic becomes an error.
    pub fn describe(plugin: &dyn Plugin) -> RResult<RString, RString> {
        match catch_unwind(AssertUnwindSafe(|| plugin.filters())) {
            Ok(filters) => match serde_json::to_string(&filters) {
                Ok(s) => RResult::ROk(s.into()),
                Err(e) => RResult::RErr(format!("descriptors do not serialise: {e}").into()),
            },
            Err(p) => RResult::RErr(format!("plugin panicked: {}", panic_text(&*p)).into()),
        }
    }

    /// `apply` entry point: decodes, runs, encodes; every panic becomes an error.
    pub fn apply(
        plugin: &dyn Plugin,
        filter: RStr<'_>,
        doc: FfiDocument,
        params_json: RStr<'_>,
        host: HostRef<'_>,
    ) -> RResult<FfiDocument, RString> {
        let run = || -> Result<FfiDocument, String> {
            let doc =
                Document::try_from(doc).map_err(|e| format!("bad document from host: {e}"))?;
            let params: Params = serde_json::from_str(params_json.as_str())
                .map_err(|e| format!("bad parameters from host: {e}"))?;
            let host = Host::from_ffi(host);
            let out = plugin
                .apply(filter.as_str(), doc, &params, &host)
                .map_err(|e| e.to_string())?;
            Ok(out.into())
        };
        match catch_unwind(AssertUnwindSafe(run)) {
            Ok(Ok(d)) => RResult::ROk(d),
            Ok(Err(e)) => RResult::RErr(e.into()),
            Err(p) => RResult::RErr(format!("plugin panicked: {}", panic_text(&*p)).into()),
        }
    }
}

/// Export a [`Plugin`] as this library's root module.
///
/// ```ignore
/// #[derive(Default)]
/// struct Invert;
/// impl restyle_sdk::Plugin for Invert { /* ... */ }
/// restyle_sdk::export_plugin!(Invert);
/// ```
/// The argument is an expression that builds the plugin; it runs once, on
/// first use.
#[macro_export]
macro_rules! export_plugin {
    ($ctor:expr) => {
        $crate::__export_plugin_with_abi!($ctor, $crate::ABI_VERSION);
    };
}

/// [`export_plugin!`] with an explicit ABI version: only for testing that
/// hosts refuse plugins built for another ABI.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_plugin_with_abi {
    ($ctor:expr, $abi:expr) => {
        #[allow(unsafe_code, non_upper_case_globals)]
        const _: () = {
            use __abi::library::{CheckTypeLayout, LibHeader, RootModuleResult};
            use __abi::prefix_type::PrefixTypeTrait as _;
            use __abi::std_types::{RResult, RStr, RString};
            use $crate::plugin::__private::abi_stable as __abi;

            fn __plugin() -> &'static dyn $crate::Plugin {
                static P: ::std::sync::OnceLock<::std::boxed::Box<dyn $crate::Plugin>> =
                    ::std::sync::OnceLock::new();
                &**P.get_or_init(|| ::std::boxed::Box::new($ctor))
            }

            extern "C" fn __describe() -> RResult<RString, RString> {
                $crate::plugin::__private::describe(__plugin())
            }

            extern "C" fn __apply(
                filter: RStr<'_>,
                doc: $crate::ffi::FfiDocument,
                params: RStr<'_>,
                host: $crate::ffi::HostRef<'_>,
            ) -> RResult<$crate::ffi::FfiDocument, RString> {
                $crate::plugin::__private::apply(__plugin(), filter, doc, params, host)
            }

            extern "C" fn __open_map(
                filter: RStr<'_>,
                request: RStr<'_>,
            ) -> RResult<$crate::ffi::MapSessionBox, RString> {
                $crate::plugin::__private::open_map(__plugin(), filter, request)
            }

            fn __root() -> $crate::ffi::PluginModRef {
                $crate::ffi::PluginMod {
                    abi_version: $abi,
                    name: RStr::from_str(env!("CARGO_PKG_NAME")),
                    version: RStr::from_str(env!("CARGO_PKG_VERSION")),
                    describe: __describe,
                    apply: __apply,
                    open_map: __open_map,
                }
                .leak_into_prefix()
            }

            extern "C" fn __loader() -> RootModuleResult {
                __abi::library::__call_root_module_loader(__root)
            }

            // The symbol name is abi_stable's; `ffi::ROOT_MODULE_SYMBOL` pins it.
            #[unsafe(no_mangle)]
            pub static _1as_0lib_1header_0root_bmodule_bloader: LibHeader = unsafe {
                LibHeader::from_constructor::<$crate::ffi::PluginModRef>(
                    __loader,
                    CheckTypeLayout::Yes,
                )
            };
        };
    };
}
