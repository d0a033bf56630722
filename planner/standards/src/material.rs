//! The plate materials the planner knows, by the names mission files use.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Plate materials the planner knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Material {
    /// Carbon or low-alloy structural steel (the receipt-inspection case).
    Steel,
    /// Austenitic or duplex stainless steel.
    StainlessSteel,
    /// Aluminium alloy plate.
    Aluminium,
}

impl Material {
    /// Longitudinal wave velocity, m/s: the usual calibration figures (handbook tables give
    /// 5890–5920 m/s for carbon steels, 5740 for austenitic stainless, 6320 for aluminium).
    pub fn longitudinal_velocity(self) -> f64 {
        match self {
            Material::Steel => 5920.0,
            Material::StainlessSteel => 5740.0,
            Material::Aluminium => 6320.0,
        }
    }

    /// Transverse (shear) wave velocity, m/s (handbook figures: 3240 carbon steel, 3100
    /// austenitic stainless, 3130 aluminium).
    pub fn transverse_velocity(self) -> f64 {
        match self {
            Material::Steel => 3240.0,
            Material::StainlessSteel => 3100.0,
            Material::Aluminium => 3130.0,
        }
    }

    /// Density, g/cm³.
    pub fn density(self) -> f64 {
        match self {
            Material::Steel => 7.85,
            Material::StainlessSteel => 7.9,
            Material::Aluminium => 2.7,
        }
    }

    /// The name used in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Material::Steel => "steel",
            Material::StainlessSteel => "stainless-steel",
            Material::Aluminium => "aluminium",
        }
    }
}
