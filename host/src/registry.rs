//! Loading plugin libraries and dispatching filter calls to them.
//!
//! Every library in the search path is opened; one that is not a Restyle
//! plugin is skipped with a warning, one built for another ABI or sdk is
//! refused with a message naming the file, the plugin and what mismatched.
//! Libraries are never unloaded (abi_stable's rule), which is fine for a
//! process that loads each once.

use std::path::{Path, PathBuf};

use abi_stable::library::{LibraryError, lib_header_from_path};
use abi_stable::std_types::{RResult, RStr};
use restyle_sdk::ffi::{self, FfiDocument, MapSessionBox, PluginModRef};
use restyle_sdk::plugin::NodeValues;
use restyle_sdk::{Curve, Document, FilterDescriptor, Params, Point};

use crate::worker::{Isolation, Outcome, Pool};

use crate::error::{Error, Result};
use crate::search_path::{Kind, files_with_suffix, search_path};
use crate::services::Services;

/// A plugin library that loaded.
pub struct LoadedPlugin {
    /// Crate name the plugin reports.
    pub name: String,
    /// Its version.
    pub version: String,
    /// The library file.
    pub path: PathBuf,
    /// Its filters.
    pub filters: Vec<FilterDescriptor>,
    module: PluginModRef,
}

impl LoadedPlugin {
    /// `name version (file)`, for messages.
    pub fn display(&self) -> String {
        format!("{} {}, {}", self.name, self.version, self.path.display())
    }
}

/// A library that was found but not used, and why.
#[derive(Clone, Debug)]
pub struct Rejected {
    /// The library file.
    pub path: PathBuf,
    /// The reason, for the user.
    pub reason: String,
    /// Refused (a plugin, but incompatible) rather than skipped (not a plugin).
    pub is_plugin: bool,
}

/// All plugins found on the search path.
pub struct Registry {
    /// Folders searched, in order.
    pub search_path: Vec<PathBuf>,
    /// Plugins that loaded, in search order.
    pub plugins: Vec<LoadedPlugin>,
    /// Libraries refused or skipped.
    pub rejected: Vec<Rejected>,
    /// Other problems worth a warning (duplicate filter ids, ...).
    pub warnings: Vec<String>,
    /// When set, filter calls run in worker processes
    /// ([`crate::worker`]); else in this process.
    isolation: Option<Isolation>,
    /// The workers kept for reuse.
    pool: Pool,
}

fn plugin_name_from_file(path: &Path) -> String {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("?");
    stem.strip_prefix(std::env::consts::DLL_PREFIX)
        .unwrap_or(stem)
        .to_owned()
}

fn describe_library_error(e: &LibraryError) -> (bool, String) {
    match e {
        LibraryError::OpenError { err, .. } => (false, format!("not a loadable library ({err})")),
        LibraryError::GetSymbolError { .. } => (
            false,
            "not a Restyle plugin (it exports no abi_stable root module)".to_owned(),
        ),
        LibraryError::IncompatibleVersionNumber {
            expected_version,
            actual_version,
            ..
        } => (
            true,
            format!(
                "built against restyle-sdk {actual_version}, this host uses {expected_version} \
                 (a 0.x minor or a major version change is incompatible); rebuild the plugin"
            ),
        ),
        LibraryError::AbiInstability(err) => (
            true,
            format!(
                "its ABI layout does not match this host's restyle-sdk: {}; rebuild the plugin",
                ffi::summarize_load_error(&err.to_string())
            ),
        ),
        other => (
            true,
            format!(
                "cannot be loaded: {}",
                ffi::summarize_load_error(&other.to_string())
            ),
        ),
    }
}

fn load_one(path: &Path) -> std::result::Result<LoadedPlugin, Rejected> {
    let reject = |is_plugin: bool, reason: String| Rejected {
        path: path.to_owned(),
        reason,
        is_plugin,
    };
    let header = lib_header_from_path(path).map_err(|e| {
        let (p, r) = describe_library_error(&e);
        reject(p, r)
    })?;
    let module = header.init_root_module::<PluginModRef>().map_err(|e| {
        let (p, r) = describe_library_error(&e);
        reject(
            p,
            format!("plugin \"{}\": {r}", plugin_name_from_file(path)),
        )
    })?;
    let name = module.name().to_string();
    let version = module.version().to_string();
    let abi = module.abi_version();
    if abi != ffi::ABI_VERSION {
        return Err(reject(
            true,
            format!(
                "plugin \"{name}\" {version} was built for Restyle ABI version {abi}, \
                 this host speaks ABI version {}; rebuild it against this restyle-sdk",
                ffi::ABI_VERSION
            ),
        ));
    }
    let json = match (module.describe())() {
        RResult::ROk(s) => s,
        RResult::RErr(e) => {
            return Err(reject(
                true,
                format!("plugin \"{name}\" failed to describe its filters: {e}"),
            ));
        }
    };
    let filters: Vec<FilterDescriptor> = serde_json::from_str(&json).map_err(|e| {
        reject(
            true,
            format!("plugin \"{name}\" sent descriptors this host cannot read: {e}"),
        )
    })?;
    if let Some(e) = filters.iter().find_map(|f| f.check_inputs().err()) {
        return Err(reject(true, format!("plugin \"{name}\": {e}")));
    }
    Ok(LoadedPlugin {
        name,
        version,
        path: path.to_owned(),
        filters,
        module,
    })
}

/// Why a plugin folder or library is not to be trusted, as ssh judges
/// key files: anyone may write to it (world-writable). A folder with the
/// sticky bit (like /tmp) counts too: others may add files to it.
fn writable_by_others(path: &Path) -> Option<String> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path).ok()?.permissions().mode();
        (mode & 0o002 != 0)
            .then(|| format!("it is writable by everyone (mode {:o})", mode & 0o7777))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

impl Registry {
    /// Load every plugin on the standard search path.
    pub fn discover() -> Self {
        Self::load_from(search_path(Kind::Plugins))
    }

    /// Load every plugin library in these folders (in order).
    pub fn load_from(dirs: Vec<PathBuf>) -> Self {
        let suffix = std::env::consts::DLL_SUFFIX;
        let mut reg = Registry {
            search_path: dirs.clone(),
            plugins: Vec::new(),
            rejected: Vec::new(),
            warnings: Vec::new(),
            isolation: None,
            pool: Pool::default(),
        };
        let mut seen_files = Vec::new();
        for dir in &dirs {
            if let Some(why) = writable_by_others(dir) {
                if dir.is_dir() {
                    reg.warnings.push(format!(
                        "skipped the plugin folder {}: {why}, so anyone could plant a library there (chmod o-w)",
                        dir.display()
                    ));
                }
                continue;
            }
            for path in files_with_suffix(dir, suffix) {
                let canon = path.canonicalize().unwrap_or_else(|_| path.clone());
                if seen_files.contains(&canon) {
                    continue;
                }
                seen_files.push(canon);
                if let Some(why) = writable_by_others(&path) {
                    reg.rejected.push(Rejected {
                        path: path.clone(),
                        reason: format!("{why}, so anyone could replace it (chmod o-w)"),
                        is_plugin: false,
                    });
                    continue;
                }
                match load_one(&path) {
                    Ok(p) => reg.add(p),
                    Err(r) => reg.rejected.push(r),
                }
            }
        }
        reg
    }

    fn add(&mut self, p: LoadedPlugin) {
        for f in &p.filters {
            if let Some((other, _)) = self.lookup(&f.id) {
                self.warnings.push(format!(
                    "filter \"{}\" of {} is hidden by the one of {}",
                    f.id,
                    p.display(),
                    other.display()
                ));
            }
        }
        self.plugins.push(p);
    }

    fn lookup(&self, id: &str) -> Option<(&LoadedPlugin, &FilterDescriptor)> {
        self.plugins
            .iter()
            .find_map(|p| p.filters.iter().find(|f| f.id == id).map(|f| (p, f)))
    }

    /// Ids of all filters, in search order.
    pub fn filter_ids(&self) -> Vec<&str> {
        let mut ids: Vec<&str> = Vec::new();
        for f in self.plugins.iter().flat_map(|p| &p.filters) {
            if !ids.contains(&f.id.as_str()) {
                ids.push(&f.id);
            }
        }
        ids
    }

    /// Every warning the user should see: rejected libraries and clashes.
    pub fn all_warnings(&self) -> Vec<String> {
        let mut w: Vec<String> = self
            .rejected
            .iter()
            .map(|r| {
                let verb = if r.is_plugin { "refused" } else { "skipped" };
                format!("{verb} {}: {}", r.path.display(), r.reason)
            })
            .collect();
        w.extend(self.warnings.iter().cloned());
        w
    }

    /// The descriptor of a filter, or an error listing what is available.
    pub fn find(&self, id: &str) -> Result<(&LoadedPlugin, &FilterDescriptor)> {
        self.lookup(id).ok_or_else(|| {
            let ids = self.filter_ids();
            let mut msg = format!("unknown filter \"{id}\"");
            if ids.is_empty() {
                msg.push_str("; no plugins were found");
            } else {
                msg.push_str(&format!("; available filters: {}", ids.join(", ")));
            }
            let refused: Vec<String> = self
                .rejected
                .iter()
                .filter(|r| r.is_plugin)
                .map(|r| format!("\n  refused {}: {}", r.path.display(), r.reason))
                .collect();
            if !refused.is_empty() {
                msg.push_str("\nplugins that could not be used:");
                msg.push_str(&refused.concat());
            }
            let dirs: Vec<String> = self
                .search_path
                .iter()
                .map(|d| d.display().to_string())
                .collect();
            msg.push_str(&format!(
                "\nsearched (set RESTYLE_PLUGIN_PATH to add folders): {}",
                dirs.join(", ")
            ));
            Error::UnknownFilter(msg)
        })
    }

    /// Run filter calls in worker processes from now on (`None`: in this
    /// process). Preview maps stay here: they are interactive sessions.
    pub fn isolate(&mut self, isolation: Option<Isolation>) {
        self.isolation = isolation;
    }

    /// Whether filter calls run in worker processes.
    pub fn isolation(&self) -> Option<&Isolation> {
        self.isolation.as_ref()
    }

    /// Run a filter on a document — in a worker process when isolation is
    /// on. The plugin's errors and panics, and a worker's death (abort,
    /// invalid memory access, the memory limit), come back as
    /// [`Error::Filter`] naming the plugin and filter; the host carries on.
    pub fn apply(
        &self,
        id: &str,
        doc: Document,
        params: &Params,
        services: &Services,
    ) -> Result<Document> {
        let Some(iso) = &self.isolation else {
            return self.apply_here(id, doc, params, services);
        };
        let (plugin, _) = self.find(id)?;
        let fail = |message: String| Error::Filter {
            filter: id.to_owned(),
            plugin: plugin.display(),
            message,
        };
        match self.pool.apply(iso, id, &doc, params, services) {
            Outcome::Done(out) => {
                restyle_sdk::curves::check_limits(
                    &out.curves,
                    out.image.width(),
                    out.image.height(),
                )
                .map_err(|e| fail(format!("it returned an invalid document: curves: {e}")))?;
                Ok(*out)
            }
            Outcome::Failed(message) => Err(fail(message)),
            Outcome::Cancelled => Err(Error::Cancelled),
            Outcome::Died(how) => Err(fail(format!(
                "its worker process {how}{}; the host went on",
                if how.contains("SIGABRT") || how.contains("SIGKILL") {
                    format!(
                        "; if it ran out of memory: each worker may use {} MiB (--max-memory)",
                        iso.max_memory >> 20
                    )
                } else {
                    String::new()
                }
            ))),
        }
    }

    /// Run a filter on a document in this process.
    pub fn apply_here(
        &self,
        id: &str,
        doc: Document,
        params: &Params,
        services: &Services,
    ) -> Result<Document> {
        let (plugin, _) = self.find(id)?;
        let fail = |message: String| Error::Filter {
            filter: id.to_owned(),
            plugin: plugin.display(),
            message,
        };
        let params_json = serde_json::to_string(params).expect("params serialise");
        let host = ffi::host_ref(services);
        let result = (plugin.module.apply())(
            RStr::from_str(id),
            FfiDocument::from(doc),
            RStr::from_str(&params_json),
            host,
        );
        match result {
            RResult::ROk(out) => Document::try_from(out)
                .map_err(|e| fail(format!("it returned an invalid document: {e}"))),
            RResult::RErr(e) => Err(fail(e.into_string())),
        }
    }
}

/// A live preview map opened in a plugin: factored once for the source
/// curves; each [`PreviewMap::update`] re-solves for new targets only.
pub struct PreviewMap {
    session: MapSessionBox,
    filter: String,
    plugin: String,
}

impl PreviewMap {
    /// The forward map at the mesh nodes for these curves' targets.
    pub fn update(&self, curves: &[Curve]) -> Result<NodeValues> {
        let json = serde_json::to_string(curves).expect("curves serialise");
        match self.session.update(RStr::from_str(&json)) {
            RResult::ROk(m) => {
                let v: Vec<Point> = m
                    .values
                    .chunks_exact(2)
                    .map(|p| Point::new(p[0], p[1]))
                    .collect();
                if v.len() != m.xs.len() * m.ys.len() {
                    return Err(Error::Filter {
                        filter: self.filter.clone(),
                        plugin: self.plugin.clone(),
                        message: "its preview map has the wrong number of nodes".into(),
                    });
                }
                Ok(NodeValues {
                    xs: m.xs.into_vec(),
                    ys: m.ys.into_vec(),
                    values: v,
                })
            }
            RResult::RErr(e) => Err(Error::Filter {
                filter: self.filter.clone(),
                plugin: self.plugin.clone(),
                message: e.into_string(),
            }),
        }
    }
}

impl Registry {
    /// Open a preview map session of a filter for a `width × height` image
    /// with these source curves (`params` resolved against its descriptor).
    pub fn open_map(
        &self,
        id: &str,
        width: u32,
        height: u32,
        curves: &[Curve],
        params: &Params,
    ) -> Result<PreviewMap> {
        let (plugin, _) = self.find(id)?;
        let fail = |message: String| Error::Filter {
            filter: id.to_owned(),
            plugin: plugin.display(),
            message,
        };
        let open = plugin
            .module
            .open_map()
            .ok_or_else(|| fail("its plugin predates preview maps; rebuild it".into()))?;
        let request = serde_json::json!({
            "width": width, "height": height, "curves": curves, "params": params,
        })
        .to_string();
        match open(RStr::from_str(id), RStr::from_str(&request)) {
            RResult::ROk(session) => Ok(PreviewMap {
                session,
                filter: id.to_owned(),
                plugin: plugin.display(),
            }),
            RResult::RErr(e) => Err(fail(e.into_string())),
        }
    }
}
