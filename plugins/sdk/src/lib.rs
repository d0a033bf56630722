//! Types and traits shared by the mission engine (`planner`) and its plugins.
//!
//! Everything a plugin and the engine exchange is defined here, in the units and frames of the
//! project's conventions: the plate frame and its named edges ([`frames`]), poses ([`pose`]), what
//! a localizer reports ([`estimate`]), what the engine asks a leg to do ([`leg`]), the camera
//! model a frame source hands over ([`camera`]), the plugin traits ([`localization`], [`drive`], [`probe`], [`source`]), the pixels a localizer reads ([`regions`]), the
//! errors a plugin returns ([`error`]) and a second core for back ends that run on the loop's
//! thread ([`join`]).
//!
//! Numbers are SI inside (metres, radians, seconds); the serialised forms of these types use
//! millimetres and degrees with the unit in the field name, as files and people expect.
//!
//! # Quick start: a plugin
//!
//! Implement a trait ([`Localizer`], [`Drive`] or [`Probe`]) and export it with
//! [`export_plugin!`]; build the crate as a `cdylib` and name it in a mission
//! (`plugins/sdk/README.md` is the author's guide):
//!
//! ```
//! use planner_sdk::{Drive, EncoderCounts, PluginError, WheelSpeeds};
//!
//! /// A drive that goes nowhere, counting nothing.
//! pub struct Parked;
//!
//! impl Drive for Parked {
//!     fn name(&self) -> &str { "parked" }
//!     fn command(&mut self, _: WheelSpeeds, _: f64) -> Result<(), PluginError> { Ok(()) }
//!     fn encoders(&mut self) -> Result<EncoderCounts, PluginError> { Ok(EncoderCounts::default()) }
//!     fn stop(&mut self) -> Result<(), PluginError> { Ok(()) }
//! }
//!
//! planner_sdk::export_plugin! {
//!     kind: drive,
//!     name: "parked",
//!     version: "0.1.0",
//!     schema: r#"{"type": "object"}"#,
//!     docs: "A drive that never moves.",
//!     plugin: Parked,
//!     create: |config: &str| {
//!         if config.contains("wheels") {
//!             return Err(PluginError::Config("parked drives have no wheels to set".into()));
//!         }
//!         Ok(Parked)
//!     },
//! }
//!
//! let d = unsafe { &*planner_plugin_descriptor() };
//! assert_eq!(d.kind, planner_sdk::abi::PluginKind::Drive as u32);
//! ```
#![deny(missing_docs)]

/// This SDK's version: what a plugin crate names in its `planner-sdk = "…"` dependency.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub mod abi;
pub mod beam;
pub mod camera;
pub mod drive;
pub mod error;
pub mod estimate;
pub mod frames;
pub mod join;
pub mod leg;
pub mod localization;
pub mod math;
pub mod pose;
pub mod probe;
pub mod regions;
pub mod source;

pub use camera::{CameraMount, DepthFrame, Intrinsics};
pub use drive::{Drive, DriveStatus, EncoderCounts, WheelSpeeds};
pub use error::PluginError;
pub use estimate::{EdgeEstimate, EstimateQuality, Localization, Refusal};
pub use frames::{EdgeSide, PlateEdge, Travel};
pub use leg::{Guidance, LegDescription, LegKind, StopCondition};
pub use localization::{LocalizationContext, Localizer};
pub use pose::Pose2;
pub use probe::{GaugeReading, Indication, Probe, ScanSample, Specimen};
pub use regions::{Regions, Window};
pub use source::FrameSource;
