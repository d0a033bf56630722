//! The scope of each standard a preset follows: materials and thickness range, with the source
//! and how sure we are of it (several clauses are not public).

use crate::mission::file::{AstmStandard, Material};
use crate::mission::model::Pattern;

/// What a standard applies to.
#[derive(Debug, Clone, PartialEq)]
pub struct Scope {
    /// The standard's name.
    pub standard: &'static str,
    /// Thinnest plate it covers, mm.
    pub min_thickness_mm: f64,
    /// Thickest plate it covers, mm, if bounded.
    pub max_thickness_mm: Option<f64>,
    /// Materials it covers.
    pub materials: &'static [Material],
    /// Where the figures come from, and how sure we are.
    pub source: &'static str,
}

/// The scope of the standard behind `pattern`, or `None` for a pattern that follows no
/// standard (receipt-grid is the yard's own pattern).
pub fn standard_scope(pattern: &Pattern) -> Option<Scope> {
    const STEELS: &[Material] = &[Material::Steel, Material::StainlessSteel];
    let astm = |standard: AstmStandard| match standard {
        AstmStandard::A435 => Scope {
            standard: "ASTM A435/A435M",
            min_thickness_mm: 12.5,
            max_thickness_mm: None,
            materials: STEELS,
            source: "A435 §1.1, plates 1/2 in [12.5 mm] and over; recalled, not verified",
        },
        AstmStandard::A578 => Scope {
            standard: "ASTM A578/A578M",
            min_thickness_mm: 10.0,
            max_thickness_mm: None,
            materials: STEELS,
            source: "A578 §1.1, plates 3/8 in [10 mm] and over; recalled, not verified",
        },
    };
    match pattern {
        Pattern::ReceiptGrid { .. } => None,
        Pattern::AstmA435Grid { standard, .. }
        | Pattern::AstmA435Transverse { standard, .. }
        | Pattern::AstmA435Longitudinal { standard, .. } => Some(astm(*standard)),
        Pattern::En10160 { .. } => Some(Scope {
            standard: "EN 10160",
            min_thickness_mm: 6.0,
            max_thickness_mm: Some(150.0),
            materials: STEELS,
            source: "EN 10160 §1, flat products 6 mm ≤ t ≤ 150 mm; recalled, not verified",
        }),
    }
}
