//! Loading plugins from shared libraries (libloading): find the library, check its ABI version
//! before anything else, check its kind, create an instance from the mission's `config:` map,
//! and wrap it in the same traits as the built-ins. Every call goes through the plugin's
//! panic-catching trampolines; a library stays loaded while anything made by it lives.

use planner_sdk::abi::{
    self, ABI_VERSION, AbiFrame, AbiLocalization, AbiStatus, AbiVersion, DriveV1_0, DriveVTable,
    FrameSourceV1_0, LocalizerV1_0, LocalizerVTable, PluginDescriptor, PluginKind, ProbeV1_0,
    ProbeVTable,
};
use planner_sdk::math::Point3;
use planner_sdk::{
    DepthFrame, Drive, DriveStatus, EncoderCounts, EstimateQuality, FrameSource, GaugeReading,
    Indication, Intrinsics, Localization, LocalizationContext, Localizer, PluginError, Probe,
    Refusal, ScanSample, WheelSpeeds,
};
use std::ffi::{CStr, CString, c_char, c_void};
use std::mem::offset_of;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;

/// Why a plugin library could not be used.
#[derive(Debug, Error)]
pub enum HostError {
    /// No such file.
    #[error("plugin {}: file not found", path.display())]
    NotFound {
        /// The path looked for.
        path: PathBuf,
    },
    /// Not found by name on the search path.
    #[error("plugin {name:?} is neither built in ({builtins}) nor found as {files} in {searched}")]
    NotOnPath {
        /// The name.
        name: String,
        /// The file names looked for.
        files: String,
        /// Built-in names for the slot.
        builtins: String,
        /// Where it was looked for.
        searched: String,
    },
    /// A library the mission names outside the folders it may load from.
    #[error("plugin {}: a mission may load plugin libraries only from the folders on PLANNER_PLUGIN_PATH; this one is outside them. Libraries are code that runs with the planner's rights: add its folder to PLANNER_PLUGIN_PATH, or pass --allow-plugin-path if you trust this mission", path.display())]
    Untrusted {
        /// The file.
        path: PathBuf,
    },
    /// The file is not a loadable library.
    #[error("plugin {}: cannot load the library: {reason}", path.display())]
    Load {
        /// The file.
        path: PathBuf,
        /// The loader's message.
        reason: String,
    },
    /// A library without the entry symbol.
    #[error("plugin {}: not a planner plugin (no `planner_plugin_descriptor` symbol)", path.display())]
    NotAPlugin {
        /// The file.
        path: PathBuf,
    },
    /// Built against an ABI this host cannot load.
    #[error("plugin {}: built for plugin ABI {plugin}, this planner speaks {host} (same major version, minor no newer, needed)", path.display())]
    IncompatibleAbi {
        /// The file.
        path: PathBuf,
        /// The plugin's ABI.
        plugin: AbiVersion,
        /// The host's ABI.
        host: AbiVersion,
    },
    /// A plugin of another kind than the slot wants.
    #[error("plugin {name} ({}) is a {found} plugin, not a {wanted} plugin", path.display())]
    WrongKind {
        /// Plugin name.
        name: String,
        /// The file.
        path: PathBuf,
        /// What it is.
        found: String,
        /// What the slot needs.
        wanted: &'static str,
    },
    /// The plugin rejected its configuration.
    #[error("plugin {name}: configuration rejected: {message}")]
    ConfigRejected {
        /// Plugin name.
        name: String,
        /// Its message.
        message: String,
    },
    /// The plugin failed to start.
    #[error("plugin {name}: could not start: {message}")]
    InitFailed {
        /// Plugin name.
        name: String,
        /// Its message.
        message: String,
    },
    /// The plugin panicked while starting.
    #[error("plugin {name}: panicked while starting: {message}")]
    Panicked {
        /// Plugin name.
        name: String,
        /// The panic message.
        message: String,
    },
}

/// A loaded plugin library and what it says of itself.
pub struct Library {
    _lib: libloading::Library,
    descriptor: *const PluginDescriptor,
    /// The file.
    pub path: PathBuf,
    /// Plugin name.
    pub name: String,
    /// Plugin version.
    pub version: String,
    /// The ABI it was built for.
    pub abi: AbiVersion,
    /// Its kind, if the code is known.
    pub kind: Option<PluginKind>,
    /// JSON Schema of its configuration.
    pub config_schema: String,
    /// Its documentation.
    pub docs: String,
}

// SAFETY: the descriptor points at the library's immutable statics, alive while `_lib` is.
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: descriptors hold NUL-terminated static strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

impl Library {
    /// Loads the library at `path` and reads its descriptor, checking the ABI version first.
    pub fn open(path: &Path) -> Result<Arc<Library>, HostError> {
        if !path.is_file() {
            return Err(HostError::NotFound {
                path: path.to_path_buf(),
            });
        }
        // SAFETY: loading runs the library's initialisers; plugins are trusted code the user
        // named in the mission.
        let lib = unsafe { libloading::Library::new(path) }.map_err(|e| HostError::Load {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        // SAFETY: the symbol's type is fixed by the ABI.
        let entry: libloading::Symbol<unsafe extern "C" fn() -> *const PluginDescriptor> =
            unsafe { lib.get(abi::ENTRY_SYMBOL) }.map_err(|_| HostError::NotAPlugin {
                path: path.to_path_buf(),
            })?;
        // SAFETY: calling the entry point has no preconditions.
        let descriptor = unsafe { entry() };
        if descriptor.is_null() {
            return Err(HostError::NotAPlugin {
                path: path.to_path_buf(),
            });
        }
        // The version first, alone: nothing else of the descriptor is read unless it fits.
        // SAFETY: every ABI version starts the descriptor with an AbiVersion.
        let version = unsafe { std::ptr::read(descriptor as *const AbiVersion) };
        if !ABI_VERSION.accepts(&version) {
            return Err(HostError::IncompatibleAbi {
                path: path.to_path_buf(),
                plugin: version,
                host: ABI_VERSION,
            });
        }
        // SAFETY: the ABI matches, so the layout does.
        let d = unsafe { &*descriptor };
        Ok(Arc::new(Library {
            path: path.to_path_buf(),
            name: text(d.name),
            version: text(d.version),
            abi: version,
            kind: PluginKind::from_code(d.kind),
            config_schema: text(d.config_schema),
            docs: text(d.docs),
            descriptor,
            _lib: lib,
        }))
    }

    /// A method the ABI added after 1.0, at `offset` in the kind's table `T`: present when the
    /// plugin was built against 1.1 or later, its table's `size` (at `size_offset`) covers the
    /// method, and the method is not null. Nothing past the plugin's own table is ever read.
    ///
    /// # Safety
    /// `F` must be the type of the field at `offset` of `T`, the plugin's kind's table.
    unsafe fn added<F: Copy>(&self, size_offset: usize, offset: usize) -> Option<F> {
        if self.abi.minor < 1 {
            return None;
        }
        let table = self.descriptor().vtable as *const u8;
        // SAFETY: a 1.1 table has its size at `size_offset`, inside the 1.1 layout.
        let size = unsafe { std::ptr::read(table.add(size_offset) as *const usize) };
        if !abi::covers(size, offset, std::mem::size_of::<Option<F>>()) {
            return None;
        }
        // SAFETY: inside the table the plugin filled in; a nullable fn pointer, per the caller.
        unsafe { std::ptr::read(table.add(offset) as *const Option<F>) }
    }

    /// What a plugin built against this library's ABI lacks, for messages: `what` (e.g. "drive
    /// reset") came with ABI 1.1.
    fn lacks(&self, what: &str) -> String {
        format!(
            "{}: built against plugin ABI {}, which has no {what} (added in 1.1; this planner \
             speaks {ABI_VERSION}); rebuild it against planner-sdk {ABI_VERSION} or later",
            self.name, self.abi
        )
    }

    fn descriptor(&self) -> &PluginDescriptor {
        // SAFETY: checked in `open`; alive while self is.
        unsafe { &*self.descriptor }
    }

    /// Takes an owned string from the plugin.
    fn take(&self, s: *mut c_char) -> String {
        if s.is_null() {
            return String::new();
        }
        // SAFETY: the plugin made it with its own allocator; it frees it.
        let t = unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned();
        unsafe { (self.descriptor().free_string)(s) };
        t
    }

    fn create(
        self: &Arc<Self>,
        wanted: PluginKind,
        config: &str,
    ) -> Result<*mut c_void, HostError> {
        if self.kind != Some(wanted) {
            return Err(HostError::WrongKind {
                name: self.name.clone(),
                path: self.path.clone(),
                found: self.kind.map_or_else(
                    || format!("unknown ({})", self.descriptor().kind),
                    |k| k.name().to_string(),
                ),
                wanted: wanted.name(),
            });
        }
        let c = CString::new(config.replace('\0', " ")).unwrap_or_default();
        let mut out: *mut c_void = std::ptr::null_mut();
        let mut err: *mut c_char = std::ptr::null_mut();
        // SAFETY: the ABI's create contract.
        let status = unsafe { (self.descriptor().create)(c.as_ptr(), &mut out, &mut err) };
        let message = self.take(err);
        let name = self.name.clone();
        match status {
            AbiStatus::Ok if !out.is_null() => Ok(out),
            AbiStatus::ConfigRejected => Err(HostError::ConfigRejected { name, message }),
            AbiStatus::Panic => Err(HostError::Panicked { name, message }),
            _ => Err(HostError::InitFailed { name, message }),
        }
    }

    fn status(&self, status: AbiStatus, err: *mut c_char) -> Result<(), PluginError> {
        let message = self.take(err);
        match status {
            AbiStatus::Ok => Ok(()),
            AbiStatus::Panic => Err(PluginError::Runtime(format!(
                "{} panicked: {message}",
                self.name
            ))),
            AbiStatus::ConfigRejected => {
                Err(PluginError::Config(format!("{}: {message}", self.name)))
            }
            AbiStatus::Error => Err(PluginError::Runtime(format!("{}: {message}", self.name))),
        }
    }
}

/// An instance living in a plugin library.
struct Instance {
    this: *mut c_void,
    lib: Arc<Library>,
}

impl Instance {
    /// An instance of `lib`, which must be a plugin of `kind`, made from `config`.
    fn create(lib: &Arc<Library>, kind: PluginKind, config: &str) -> Result<Instance, HostError> {
        Ok(Instance {
            this: lib.create(kind, config)?,
            lib: lib.clone(),
        })
    }

    /// Calls into the plugin with an error out-parameter; the status becomes a result.
    fn call(
        &self,
        f: impl FnOnce(*mut c_void, *mut *mut c_char) -> AbiStatus,
    ) -> Result<(), PluginError> {
        let mut err = std::ptr::null_mut();
        let status = f(self.this, &mut err);
        self.lib.status(status, err)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // The instance goes before the library can: `lib` is dropped after this runs.
        // SAFETY: `this` came from the library's create.
        unsafe { (self.lib.descriptor().destroy)(self.this) };
    }
}

/// A localizer from a plugin library.
pub struct LibLocalizer {
    i: Instance,
}

impl LibLocalizer {
    /// Creates the library's localizer from `config` (JSON text).
    pub fn new(lib: &Arc<Library>, config: &str) -> Result<Self, HostError> {
        Ok(LibLocalizer {
            i: Instance::create(lib, PluginKind::Localizer, config)?,
        })
    }
}

impl LibLocalizer {
    fn vt(&self) -> &LocalizerV1_0 {
        // SAFETY: every 1.x localizer table starts with ABI 1.0's methods.
        unsafe { &*(self.i.lib.descriptor().vtable as *const LocalizerV1_0) }
    }
}

impl Localizer for LibLocalizer {
    fn name(&self) -> &str {
        &self.i.lib.name
    }

    fn start(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's localizer contract.
        self.i
            .call(|this, err| unsafe { (self.vt().start)(this, err) })
    }

    fn stop(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's localizer contract.
        self.i
            .call(|this, err| unsafe { (self.vt().stop)(this, err) })
    }

    fn localize(
        &mut self,
        frame: &DepthFrame<'_>,
        ctx: &LocalizationContext<'_>,
    ) -> Result<Localization, PluginError> {
        let lib = &self.i.lib;
        let vt = self.vt();
        let f = AbiFrame {
            data: frame.data.as_ptr(),
            len: frame.data.len(),
            intrinsics: abi::intrinsics_to_abi(frame.intrinsics),
            time_s: frame.time_s,
        };
        let c = abi::context_to_abi(ctx);
        let mut out = AbiLocalization {
            refused: 0,
            estimate: Default::default(),
            reason: std::ptr::null_mut(),
        };
        let mut err = std::ptr::null_mut();
        // SAFETY: the ABI's localize contract; the frame outlives the call.
        let status = unsafe { (vt.localize)(self.i.this, &f, &c, &mut out, &mut err) };
        lib.status(status, err)?;
        if out.refused != 0 {
            let e = &out.estimate;
            let quality =
                (e.edge_points > 0 || e.plane_residual > 0.0).then_some(EstimateQuality {
                    edge_points: e.edge_points,
                    line_residual: e.line_residual,
                    plane_residual: e.plane_residual,
                    missing_fraction: e.missing_fraction,
                    ..EstimateQuality::default()
                });
            Ok(Localization::Refused(Refusal {
                reason: lib.take(out.reason),
                quality,
            }))
        } else {
            Ok(Localization::Estimate(abi::estimate_from_abi(
                &out.estimate,
            )))
        }
    }

    fn edge_points(&self) -> &[Point3] {
        // SAFETY: the field's type is EdgePointsFn.
        let f: Option<abi::EdgePointsFn> = unsafe {
            self.i.lib.added(
                offset_of!(LocalizerVTable, size),
                offset_of!(LocalizerVTable, edge_points),
            )
        };
        let Some(f) = f else { return &[] };
        let (mut data, mut len) = (std::ptr::null(), 0usize);
        // SAFETY: the ABI's edge_points contract.
        let called = self
            .i
            .call(|this, err| unsafe { f(this, &mut data, &mut len, err) });
        if called.is_err() || data.is_null() {
            return &[];
        }
        // SAFETY: `len` triples of f64, valid until the next call into the instance, which
        // needs `&mut self`; a Point3 is three contiguous f64.
        unsafe { std::slice::from_raw_parts(data as *const Point3, len) }
    }
}

/// A drive from a plugin library.
pub struct LibDrive {
    i: Instance,
}

impl LibDrive {
    /// Creates the library's drive from `config` (JSON text).
    pub fn new(lib: &Arc<Library>, config: &str) -> Result<Self, HostError> {
        Ok(LibDrive {
            i: Instance::create(lib, PluginKind::Drive, config)?,
        })
    }

    fn vt(&self) -> &DriveV1_0 {
        // SAFETY: every 1.x drive table starts with ABI 1.0's methods.
        unsafe { &*(self.i.lib.descriptor().vtable as *const DriveV1_0) }
    }

    fn call(
        &self,
        f: impl FnOnce(&DriveV1_0, *mut c_void, *mut *mut c_char) -> AbiStatus,
    ) -> Result<(), PluginError> {
        self.i.call(|this, err| f(self.vt(), this, err))
    }
}

impl Drive for LibDrive {
    fn name(&self) -> &str {
        &self.i.lib.name
    }
    fn enable(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's drive contract.
        self.call(|vt, this, err| unsafe { (vt.enable)(this, err) })
    }
    fn command(&mut self, speeds: WheelSpeeds, dt: f64) -> Result<(), PluginError> {
        // SAFETY: the ABI's drive contract.
        self.call(|vt, this, err| unsafe { (vt.command)(this, speeds.left, speeds.right, dt, err) })
    }
    fn encoders(&mut self) -> Result<EncoderCounts, PluginError> {
        let (mut l, mut r) = (0i64, 0i64);
        // SAFETY: the ABI's drive contract.
        self.call(|vt, this, err| unsafe { (vt.encoders)(this, &mut l, &mut r, err) })?;
        Ok(EncoderCounts { left: l, right: r })
    }
    fn stop(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's drive contract.
        self.call(|vt, this, err| unsafe { (vt.stop)(this, err) })
    }
    fn estop(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's drive contract.
        self.call(|vt, this, err| unsafe { (vt.estop)(this, err) })
    }

    fn reset(&mut self) -> Result<(), PluginError> {
        // SAFETY: the field's type is CallFn.
        let f: Option<abi::CallFn> = unsafe {
            self.i.lib.added(
                offset_of!(DriveVTable, size),
                offset_of!(DriveVTable, reset),
            )
        };
        match f {
            // SAFETY: the ABI's drive contract.
            Some(f) => self.i.call(|this, err| unsafe { f(this, err) }),
            None => Err(PluginError::Runtime(format!(
                "{}; restart the planner to clear the plugin's fault",
                self.i.lib.lacks("drive reset")
            ))),
        }
    }

    fn status(&mut self) -> DriveStatus {
        // SAFETY: the field's type is DriveStatusFn.
        let f: Option<abi::DriveStatusFn> = unsafe {
            self.i.lib.added(
                offset_of!(DriveVTable, size),
                offset_of!(DriveVTable, status),
            )
        };
        // A 1.0 drive cannot say; its commands' answers are what the executor goes by.
        let Some(f) = f else {
            return DriveStatus::Ready;
        };
        let mut out = abi::AbiDriveStatus {
            code: abi::DriveStatusCode::Ready as u32,
            message: std::ptr::null_mut(),
        };
        // SAFETY: the ABI's drive status contract.
        match self.i.call(|this, err| unsafe { f(this, &mut out, err) }) {
            Err(e) => DriveStatus::Fault(e.to_string()),
            Ok(()) => {
                let message = self.i.lib.take(out.message);
                match out.code {
                    0 => DriveStatus::Ready,
                    1 => DriveStatus::Stopped,
                    2 => DriveStatus::Fault(message),
                    c => DriveStatus::Fault(format!("unknown drive status code {c}")),
                }
            }
        }
    }
}

/// A probe from a plugin library.
pub struct LibProbe {
    i: Instance,
}

impl LibProbe {
    /// Creates the library's probe from `config` (JSON text).
    pub fn new(lib: &Arc<Library>, config: &str) -> Result<Self, HostError> {
        Ok(LibProbe {
            i: Instance::create(lib, PluginKind::Probe, config)?,
        })
    }

    fn vt(&self) -> &ProbeV1_0 {
        // SAFETY: every 1.x probe table starts with ABI 1.0's methods.
        unsafe { &*(self.i.lib.descriptor().vtable as *const ProbeV1_0) }
    }
}

impl LibProbe {
    /// A lifecycle call ABI 1.1 added: a 1.0 probe has none, and has nothing to start.
    fn lifecycle(&self, offset: usize) -> Result<(), PluginError> {
        // SAFETY: the fields at these offsets are CallFn.
        let f: Option<abi::CallFn> =
            unsafe { self.i.lib.added(offset_of!(ProbeVTable, size), offset) };
        match f {
            // SAFETY: the ABI's probe contract.
            Some(f) => self.i.call(|this, err| unsafe { f(this, err) }),
            None => Ok(()),
        }
    }
}

impl Probe for LibProbe {
    fn name(&self) -> &str {
        &self.i.lib.name
    }
    fn start(&mut self) -> Result<(), PluginError> {
        self.lifecycle(offset_of!(ProbeVTable, start))
    }
    fn stop(&mut self) -> Result<(), PluginError> {
        self.lifecycle(offset_of!(ProbeVTable, stop))
    }
    fn start_scan(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's probe contract.
        self.i
            .call(|this, err| unsafe { (self.vt().start_scan)(this, err) })
    }
    fn stop_scan(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's probe contract.
        self.i
            .call(|this, err| unsafe { (self.vt().stop_scan)(this, err) })
    }
    fn sample(&mut self) -> Result<ScanSample, PluginError> {
        let mut out = abi::AbiScanSample::default();
        let mut err = std::ptr::null_mut();
        // SAFETY: the ABI's probe contract.
        let s = unsafe { (self.vt().sample)(self.i.this, &mut out, &mut err) };
        self.i.lib.status(s, err)?;
        Ok(ScanSample::new(
            out.back_wall,
            (out.has_indication != 0).then_some(Indication {
                depth: out.depth,
                amplitude: out.amplitude,
            }),
        ))
    }
    fn gauge(&mut self) -> Result<GaugeReading, PluginError> {
        let mut t = 0.0;
        let mut err = std::ptr::null_mut();
        // SAFETY: the ABI's probe contract.
        let s = unsafe { (self.vt().gauge)(self.i.this, &mut t, &mut err) };
        self.i.lib.status(s, err)?;
        Ok(GaugeReading::single(t))
    }
}

/// A frame source from a plugin library.
pub struct LibFrameSource {
    i: Instance,
    intrinsics: Intrinsics,
}

impl LibFrameSource {
    /// Creates the library's frame source from `config` (JSON text) and asks its intrinsics.
    pub fn new(lib: &Arc<Library>, config: &str) -> Result<Self, HostError> {
        let mut s = LibFrameSource {
            i: Instance::create(lib, PluginKind::FrameSource, config)?,
            intrinsics: Intrinsics::D435_848X480,
        };
        let mut k = abi::intrinsics_to_abi(&s.intrinsics);
        let mut err = std::ptr::null_mut();
        // SAFETY: the ABI's frame-source contract.
        let st = unsafe { (s.vt().intrinsics)(s.i.this, &mut k, &mut err) };
        s.i.lib.status(st, err).map_err(|e| HostError::InitFailed {
            name: lib.name.clone(),
            message: e.to_string(),
        })?;
        s.intrinsics = abi::intrinsics_from_abi(&k);
        Ok(s)
    }

    fn vt(&self) -> &FrameSourceV1_0 {
        // SAFETY: every 1.x frame-source table starts with ABI 1.0's methods.
        unsafe { &*(self.i.lib.descriptor().vtable as *const FrameSourceV1_0) }
    }
}

impl FrameSource for LibFrameSource {
    fn name(&self) -> &str {
        &self.i.lib.name
    }
    fn start(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's frame-source contract.
        self.i
            .call(|this, err| unsafe { (self.vt().start)(this, err) })
    }
    fn stop(&mut self) -> Result<(), PluginError> {
        // SAFETY: the ABI's frame-source contract.
        self.i
            .call(|this, err| unsafe { (self.vt().stop)(this, err) })
    }
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
    fn frame(&mut self, time_s: f64) -> Result<Option<&[u16]>, PluginError> {
        let (mut data, mut len) = (std::ptr::null(), 0usize);
        let mut err = std::ptr::null_mut();
        // SAFETY: the ABI's frame-source contract.
        let s = unsafe { (self.vt().frame)(self.i.this, time_s, &mut data, &mut len, &mut err) };
        self.i.lib.status(s, err)?;
        if data.is_null() {
            return Ok(None);
        }
        // SAFETY: the plugin keeps the frame alive until the next call, which needs &mut self.
        Ok(Some(unsafe { std::slice::from_raw_parts(data, len) }))
    }
}

/// Where a mission may load plugin libraries from. A library is code: loading it runs its
/// initialisers with the planner's rights, before any check of what it is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Trust {
    /// Also load a library the mission names by path, or from a `plugins` folder beside the
    /// mission (`--allow-plugin-path`); otherwise only from `PLANNER_PLUGIN_PATH`.
    pub mission_paths: bool,
}

/// The folders on `PLANNER_PLUGIN_PATH`.
pub fn plugin_path() -> Vec<PathBuf> {
    std::env::var_os("PLANNER_PLUGIN_PATH")
        .map(|v| std::env::split_paths(&v).collect())
        .unwrap_or_default()
}

/// Where a plugin named in a mission is: a path (relative to the mission's folder) when it
/// looks like one, else `lib<name>.so` or `<name>.so` on `PLANNER_PLUGIN_PATH`, then (when
/// `trust` allows) in a `plugins` folder beside the mission. A path outside
/// `PLANNER_PLUGIN_PATH` is refused unless `trust` allows mission paths.
pub fn locate(
    name: &str,
    mission_dir: Option<&Path>,
    builtins: &str,
    trust: Trust,
) -> Result<PathBuf, HostError> {
    let looks_like_path = name.contains('/')
        || name.ends_with(".so")
        || name.ends_with(".dylib")
        || name.ends_with(".dll");
    if looks_like_path {
        let p = Path::new(name);
        let p = match mission_dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p.to_path_buf(),
        };
        if trust.mission_paths {
            return Ok(p);
        }
        // Compared as the files really are, so that `..` or a link cannot step outside.
        let real =
            std::fs::canonicalize(&p).map_err(|_| HostError::NotFound { path: p.clone() })?;
        let inside = plugin_path()
            .iter()
            .filter_map(|d| std::fs::canonicalize(d).ok())
            .any(|d| real.starts_with(d));
        return if inside {
            Ok(real)
        } else {
            Err(HostError::Untrusted { path: p })
        };
    }
    let mut dirs = plugin_path();
    if let Some(d) = mission_dir
        && trust.mission_paths
    {
        dirs.push(d.join("plugins"));
    }
    let file_names = [
        format!("lib{}.so", name.replace('-', "_")),
        format!("{name}.so"),
    ];
    for d in &dirs {
        for f in &file_names {
            let p = d.join(f);
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(HostError::NotOnPath {
        name: name.into(),
        files: file_names.join(" or "),
        builtins: builtins.into(),
        searched: if dirs.is_empty() {
            "no folder (PLANNER_PLUGIN_PATH is unset)".into()
        } else {
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        },
    })
}
