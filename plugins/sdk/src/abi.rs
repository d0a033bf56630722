//! The plugin side of the C ABI: the trampolines that turn the traits into the tables of
//! [`planner_plugin_abi`] (re-exported here, so `planner_sdk::abi::X` names every ABI type),
//! with every panic caught at the boundary, and the conversions of values across it.
//!
//! Plugin authors do not write any of this by hand: [`crate::export_plugin!`] generates the
//! descriptor and the trampolines.

pub use planner_plugin_abi::*;

use crate::drive::{Drive, DriveStatus, WheelSpeeds};
use crate::error::PluginError;
use crate::estimate::{EdgeEstimate, EstimateQuality, Localization};
use crate::frames::EdgeSide;
use crate::localization::{LocalizationContext, Localizer};
use crate::math::Point3;
use crate::probe::Probe;
use crate::source::FrameSource;
use crate::{CameraMount, DepthFrame, Intrinsics};
use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

// Edge points cross the boundary as `[f64; 3]` triples: a Point3 must be exactly one.
const _: () = assert!(
    std::mem::size_of::<Point3>() == 24 && std::mem::align_of::<Point3>() == 8,
    "Point3 is no longer three contiguous f64"
);

/// Hands a message over as an owned C string.
pub fn owned(message: &str) -> *mut c_char {
    CString::new(message.replace('\0', " "))
        .unwrap_or_default()
        .into_raw()
}

/// Frees a string made by [`owned`] (the `free_string` every descriptor exports).
///
/// # Safety
/// `s` must come from [`owned`] in this library, or be null.
pub unsafe extern "C" fn free_string(s: *mut c_char) {
    if !s.is_null() {
        // SAFETY: made by CString::into_raw in `owned`.
        drop(unsafe { CString::from_raw(s) });
    }
}

/// What a caught panic said (its message, when it has one).
pub fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".into()
    }
}

/// Runs `f` with panics caught: the status and, on failure, an owned message in `err`.
///
/// # Safety
/// `err` must be null or valid for a write.
pub unsafe fn guard(
    err: *mut *mut c_char,
    f: impl FnOnce() -> Result<(), PluginError>,
) -> AbiStatus {
    let (status, message) = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => return AbiStatus::Ok,
        Ok(Err(PluginError::Config(m))) => (AbiStatus::ConfigRejected, m),
        Ok(Err(e)) => (AbiStatus::Error, e.to_string()),
        Err(p) => (AbiStatus::Panic, panic_message(p)),
    };
    if !err.is_null() {
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { *err = owned(&message) };
    }
    status
}

/// What a plugin library builds its instances with ([`crate::export_plugin!`] implements it).
pub trait Factory {
    /// The plugin type.
    type Plugin;
    /// Builds an instance from the configuration as JSON text (empty for none).
    fn create(config: &str) -> Result<Self::Plugin, PluginError>;
}

/// `create` for a factory.
///
/// # Safety
/// Called by the host with a NUL-terminated `config` and writable `out` and `err`.
pub unsafe extern "C" fn create<F: Factory>(
    config: *const c_char,
    out: *mut *mut c_void,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: the host passes a NUL-terminated string, or null for none.
    let text = if config.is_null() {
        String::new()
    } else {
        unsafe { CStr::from_ptr(config) }
            .to_string_lossy()
            .into_owned()
    };
    // SAFETY: err is the host's out-parameter.
    unsafe {
        guard(err, || {
            let p = F::create(&text)?;
            *out = Box::into_raw(Box::new(p)) as *mut c_void;
            Ok(())
        })
    }
}

/// `destroy` for a plugin type.
///
/// # Safety
/// `this` must come from [`create`] for the same type.
pub unsafe extern "C" fn destroy<T>(this: *mut c_void) {
    if !this.is_null() {
        // Drop may panic; it must not unwind into the host.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(this as *mut T) })
        }));
    }
}

/// Converts an estimate for the boundary.
pub fn estimate_to_abi(e: &EdgeEstimate) -> AbiEstimate {
    AbiEstimate {
        edge_side: e.edge_side.sign() as i32,
        parallel_distance: e.parallel_distance,
        skew: e.skew,
        has_perpendicular: e.perpendicular_distance.is_some() as u8,
        perpendicular_distance: e.perpendicular_distance.unwrap_or(0.0),
        edge_points: e.quality.edge_points,
        line_residual: e.quality.line_residual,
        plane_residual: e.quality.plane_residual,
        missing_fraction: e.quality.missing_fraction,
    }
}

fn side(code: i32) -> EdgeSide {
    if code > 0 {
        EdgeSide::Left
    } else {
        EdgeSide::Right
    }
}

/// Converts an estimate back from the boundary.
pub fn estimate_from_abi(a: &AbiEstimate) -> EdgeEstimate {
    EdgeEstimate {
        edge_side: side(a.edge_side),
        parallel_distance: a.parallel_distance,
        skew: a.skew,
        perpendicular_distance: (a.has_perpendicular != 0).then_some(a.perpendicular_distance),
        quality: EstimateQuality {
            edge_points: a.edge_points,
            line_residual: a.line_residual,
            plane_residual: a.plane_residual,
            missing_fraction: a.missing_fraction,
            ..EstimateQuality::default()
        },
    }
}

/// Converts a context for the boundary.
pub fn context_to_abi(c: &LocalizationContext<'_>) -> AbiContext {
    let m = c.mount;
    AbiContext {
        mount: [
            m.position.x,
            m.position.y,
            m.position.z,
            m.yaw,
            m.pitch,
            m.roll,
        ],
        plate_thickness: c.plate_thickness,
        edge_side: c.edge_side.sign() as i32,
        has_raster_start: c.raster_start.is_some() as u8,
        raster_start: c.raster_start.unwrap_or(0.0),
        has_previous: c.previous.is_some() as u8,
        previous: c.previous.map(estimate_to_abi).unwrap_or_default(),
    }
}

/// Converts intrinsics back from the boundary.
pub fn intrinsics_from_abi(k: &AbiIntrinsics) -> Intrinsics {
    Intrinsics {
        width: k.width,
        height: k.height,
        fx: k.fx,
        fy: k.fy,
        ppx: k.ppx,
        ppy: k.ppy,
        depth_scale: k.depth_scale,
    }
}

/// Converts intrinsics for the boundary.
pub fn intrinsics_to_abi(k: &Intrinsics) -> AbiIntrinsics {
    AbiIntrinsics {
        width: k.width,
        height: k.height,
        fx: k.fx,
        fy: k.fy,
        ppx: k.ppx,
        ppy: k.ppy,
        depth_scale: k.depth_scale,
    }
}

unsafe extern "C" fn localize<T: Localizer>(
    this: *mut c_void,
    frame: *const AbiFrame,
    ctx: *const AbiContext,
    out: *mut AbiLocalization,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: the host passes the pointers create() gave it and valid frame/context/out.
    unsafe {
        guard(err, || {
            let t = &mut *(this as *mut T);
            let f = &*frame;
            let c = &*ctx;
            let k = intrinsics_from_abi(&f.intrinsics);
            let data = if f.data.is_null() {
                &[][..]
            } else {
                std::slice::from_raw_parts(f.data, f.len)
            };
            let mount = CameraMount {
                position: Point3::new(c.mount[0], c.mount[1], c.mount[2]),
                yaw: c.mount[3],
                pitch: c.mount[4],
                roll: c.mount[5],
            };
            let previous = (c.has_previous != 0).then(|| estimate_from_abi(&c.previous));
            let context = LocalizationContext {
                mount: &mount,
                plate_thickness: c.plate_thickness,
                edge_side: side(c.edge_side),
                raster_start: (c.has_raster_start != 0).then_some(c.raster_start),
                previous: previous.as_ref(),
            };
            let result = t.localize(
                &DepthFrame {
                    data,
                    intrinsics: &k,
                    time_s: f.time_s,
                },
                &context,
            )?;
            let o = &mut *out;
            match result {
                Localization::Estimate(e) => {
                    o.refused = 0;
                    o.estimate = estimate_to_abi(&e);
                    o.reason = std::ptr::null_mut();
                }
                Localization::Refused(r) => {
                    o.refused = 1;
                    o.estimate = AbiEstimate {
                        edge_points: r.quality.map_or(0, |q| q.edge_points),
                        line_residual: r.quality.map_or(0.0, |q| q.line_residual),
                        plane_residual: r.quality.map_or(0.0, |q| q.plane_residual),
                        missing_fraction: r.quality.map_or(0.0, |q| q.missing_fraction),
                        ..AbiEstimate::default()
                    };
                    o.reason = owned(&r.reason);
                }
            }
            Ok(())
        })
    }
}

/// A trampoline for a trait method with no arguments but the instance: panics caught, the
/// error handed over as an owned string.
macro_rules! call_without_arguments {
    ($name:ident, $trait:ident, $method:ident) => {
        unsafe extern "C" fn $name<T: $trait>(
            this: *mut c_void,
            err: *mut *mut c_char,
        ) -> AbiStatus {
            // SAFETY: `this` came from create() for T.
            unsafe { guard(err, || (&mut *(this as *mut T)).$method()) }
        }
    };
}

/// The vtables of a plugin type.
pub struct VTables<T>(std::marker::PhantomData<T>);

call_without_arguments!(localizer_start, Localizer, start);

call_without_arguments!(localizer_stop, Localizer, stop);

unsafe extern "C" fn localizer_edge_points<T: Localizer>(
    this: *mut c_void,
    data: *mut *const [f64; 3],
    len: *mut usize,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T; data and len are the host's. A Point3 is three
    // contiguous f64 (nalgebra's storage is `[f64; 3]`, repr(C)).
    unsafe {
        guard(err, || {
            let pts = (*(this as *mut T)).edge_points();
            *data = pts.as_ptr() as *const [f64; 3];
            *len = pts.len();
            Ok(())
        })
    }
}

impl<T: Localizer> VTables<T> {
    /// The localizer vtable of `T`.
    pub const LOCALIZER: LocalizerVTable = LocalizerVTable {
        v1_0: LocalizerV1_0 {
            start: localizer_start::<T>,
            stop: localizer_stop::<T>,
            localize: localize::<T>,
        },
        size: std::mem::size_of::<LocalizerVTable>(),
        edge_points: Some(localizer_edge_points::<T>),
    };
}

call_without_arguments!(source_start, FrameSource, start);

call_without_arguments!(source_stop, FrameSource, stop);

unsafe extern "C" fn source_intrinsics<T: FrameSource>(
    this: *mut c_void,
    out: *mut AbiIntrinsics,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T; out is the host's.
    unsafe {
        guard(err, || {
            *out = intrinsics_to_abi(&(*(this as *mut T)).intrinsics());
            Ok(())
        })
    }
}

unsafe extern "C" fn source_frame<T: FrameSource>(
    this: *mut c_void,
    time_s: f64,
    data: *mut *const u16,
    len: *mut usize,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T; data and len are the host's.
    unsafe {
        guard(err, || {
            match (*(this as *mut T)).frame(time_s)? {
                Some(f) => {
                    *data = f.as_ptr();
                    *len = f.len();
                }
                None => {
                    *data = std::ptr::null();
                    *len = 0;
                }
            }
            Ok(())
        })
    }
}

impl<T: FrameSource> VTables<T> {
    /// The frame-source vtable of `T`.
    pub const FRAME_SOURCE: FrameSourceVTable = FrameSourceVTable {
        v1_0: FrameSourceV1_0 {
            start: source_start::<T>,
            stop: source_stop::<T>,
            intrinsics: source_intrinsics::<T>,
            frame: source_frame::<T>,
        },
        size: std::mem::size_of::<FrameSourceVTable>(),
    };
}

call_without_arguments!(drive_enable, Drive, enable);
call_without_arguments!(drive_stop, Drive, stop);
call_without_arguments!(drive_estop, Drive, estop);
call_without_arguments!(drive_reset, Drive, reset);

unsafe extern "C" fn drive_status<T: Drive>(
    this: *mut c_void,
    out: *mut AbiDriveStatus,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T; out is the host's.
    unsafe {
        guard(err, || {
            let (code, message) = match (&mut *(this as *mut T)).status() {
                DriveStatus::Ready => (DriveStatusCode::Ready, std::ptr::null_mut()),
                DriveStatus::Stopped => (DriveStatusCode::Stopped, std::ptr::null_mut()),
                DriveStatus::Fault(f) => (DriveStatusCode::Fault, owned(&f)),
            };
            *out = AbiDriveStatus {
                code: code as u32,
                message,
            };
            Ok(())
        })
    }
}

unsafe extern "C" fn drive_command<T: Drive>(
    this: *mut c_void,
    left: f64,
    right: f64,
    dt: f64,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T.
    unsafe {
        guard(err, || {
            (&mut *(this as *mut T)).command(WheelSpeeds { left, right }, dt)
        })
    }
}

unsafe extern "C" fn drive_encoders<T: Drive>(
    this: *mut c_void,
    l: *mut i64,
    r: *mut i64,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T; l and r are the host's out-parameters.
    unsafe {
        guard(err, || {
            let e = (&mut *(this as *mut T)).encoders()?;
            *l = e.left;
            *r = e.right;
            Ok(())
        })
    }
}

impl<T: Drive> VTables<T> {
    /// The drive vtable of `T`.
    pub const DRIVE: DriveVTable = DriveVTable {
        v1_0: DriveV1_0 {
            enable: drive_enable::<T>,
            command: drive_command::<T>,
            encoders: drive_encoders::<T>,
            stop: drive_stop::<T>,
            estop: drive_estop::<T>,
        },
        size: std::mem::size_of::<DriveVTable>(),
        reset: Some(drive_reset::<T>),
        status: Some(drive_status::<T>),
    };
}

call_without_arguments!(probe_start, Probe, start_scan);

call_without_arguments!(probe_stop, Probe, stop_scan);
call_without_arguments!(probe_lifecycle_start, Probe, start);
call_without_arguments!(probe_lifecycle_stop, Probe, stop);

unsafe extern "C" fn probe_sample<T: Probe>(
    this: *mut c_void,
    out: *mut AbiScanSample,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T; out is the host's.
    unsafe {
        guard(err, || {
            let s = (&mut *(this as *mut T)).sample()?;
            *out = AbiScanSample {
                back_wall: s.back_wall,
                has_indication: s.indication.is_some() as u8,
                depth: s.indication.map_or(0.0, |i| i.depth),
                amplitude: s.indication.map_or(0.0, |i| i.amplitude),
            };
            Ok(())
        })
    }
}

unsafe extern "C" fn probe_gauge<T: Probe>(
    this: *mut c_void,
    out: *mut f64,
    err: *mut *mut c_char,
) -> AbiStatus {
    // SAFETY: `this` came from create() for T; out is the host's.
    unsafe {
        guard(err, || {
            *out = (&mut *(this as *mut T)).gauge()?.thickness;
            Ok(())
        })
    }
}

impl<T: Probe> VTables<T> {
    /// The probe vtable of `T`.
    pub const PROBE: ProbeVTable = ProbeVTable {
        v1_0: ProbeV1_0 {
            start_scan: probe_start::<T>,
            stop_scan: probe_stop::<T>,
            sample: probe_sample::<T>,
            gauge: probe_gauge::<T>,
        },
        size: std::mem::size_of::<ProbeVTable>(),
        start: Some(probe_lifecycle_start::<T>),
        stop: Some(probe_lifecycle_stop::<T>),
    };
}

/// Exports a plugin: the entry symbol, its descriptor, and the type-checked trampolines.
///
/// ```
/// use planner_sdk::{Localizer, Localization, Refusal, LocalizationContext, DepthFrame, PluginError};
///
/// /// Refuses every frame: the smallest localizer there is.
/// pub struct Never;
///
/// impl Localizer for Never {
///     fn name(&self) -> &str { "never" }
///     fn localize(&mut self, _: &DepthFrame<'_>, _: &LocalizationContext<'_>) -> Result<Localization, PluginError> {
///         Ok(Localization::Refused(Refusal { reason: "never sure".into(), quality: None }))
///     }
/// }
///
/// planner_sdk::export_plugin! {
///     kind: localizer,
///     name: "never",
///     version: "0.1.0",
///     schema: r#"{"type": "object"}"#,
///     docs: "Refuses every frame.",
///     plugin: Never,
///     create: |_config: &str| Ok(Never),
/// }
///
/// // The host finds this symbol and checks the ABI first.
/// let d = unsafe { &*planner_plugin_descriptor() };
/// assert_eq!(d.abi, planner_sdk::abi::ABI_VERSION);
/// ```
#[macro_export]
macro_rules! export_plugin {
    (
        kind: $kind:ident,
        name: $name:literal,
        version: $version:expr,
        schema: $schema:expr,
        docs: $docs:expr,
        plugin: $ty:ty,
        create: $create:expr $(,)?
    ) => {
        #[doc(hidden)]
        pub struct __PlannerPluginFactory;
        impl $crate::abi::Factory for __PlannerPluginFactory {
            type Plugin = $ty;
            fn create(config: &str) -> ::std::result::Result<$ty, $crate::PluginError> {
                let f: fn(&str) -> ::std::result::Result<$ty, $crate::PluginError> = $create;
                f(config)
            }
        }
        #[doc(hidden)]
        pub static __PLANNER_PLUGIN_DESCRIPTOR: $crate::abi::StaticDescriptor =
            $crate::abi::StaticDescriptor($crate::abi::PluginDescriptor {
                abi: $crate::abi::ABI_VERSION,
                name: concat!($name, "\0").as_ptr() as *const ::std::ffi::c_char,
                version: {
                    const V: &str = $version;
                    const B: &[u8] = V.as_bytes();
                    // Versions are short ASCII; copied into a NUL-terminated array at compile time.
                    const N: usize = B.len() + 1;
                    const A: [u8; N] = {
                        let mut a = [0u8; N];
                        let mut i = 0;
                        while i < B.len() {
                            a[i] = B[i];
                            i += 1;
                        }
                        a
                    };
                    A.as_ptr() as *const ::std::ffi::c_char
                },
        kind: $crate::export_plugin!(@kind $kind) as u32,
                config_schema: concat!($schema, "\0").as_ptr() as *const ::std::ffi::c_char,
                docs: concat!($docs, "\0").as_ptr() as *const ::std::ffi::c_char,
                create: $crate::abi::create::<__PlannerPluginFactory>,
                destroy: $crate::abi::destroy::<$ty>,
                free_string: $crate::abi::free_string,
        vtable: $crate::export_plugin!(@vtable $kind, $ty),
            });
        /// The plugin's entry point: its descriptor.
        #[unsafe(no_mangle)]
        pub extern "C" fn planner_plugin_descriptor() -> *const $crate::abi::PluginDescriptor {
            &__PLANNER_PLUGIN_DESCRIPTOR.0
        }
    };
    (@kind localizer) => {
        $crate::abi::PluginKind::Localizer
    };
    (@kind drive) => {
        $crate::abi::PluginKind::Drive
    };
    (@kind frame_source) => {
        $crate::abi::PluginKind::FrameSource
    };
    (@kind probe) => {
        $crate::abi::PluginKind::Probe
    };
    (@vtable localizer, $ty:ty) => {
        &$crate::abi::VTables::<$ty>::LOCALIZER as *const $crate::abi::LocalizerVTable
            as *const ::std::ffi::c_void
    };
    (@vtable drive, $ty:ty) => {
        &$crate::abi::VTables::<$ty>::DRIVE as *const $crate::abi::DriveVTable
            as *const ::std::ffi::c_void
    };
    (@vtable frame_source, $ty:ty) => {
        &$crate::abi::VTables::<$ty>::FRAME_SOURCE as *const $crate::abi::FrameSourceVTable
            as *const ::std::ffi::c_void
    };
    (@vtable probe, $ty:ty) => {
        &$crate::abi::VTables::<$ty>::PROBE as *const $crate::abi::ProbeVTable
            as *const ::std::ffi::c_void
    };
}
