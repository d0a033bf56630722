//! Which standard's scope a pattern falls under (receipt-grid, the yard's own pattern, under none).

use crate::file::AstmStandard;
use crate::model::Pattern;
use planner_standards::scope::{self, Scope};

/// The scope of the standard behind `pattern`, or `None` for a pattern that follows no
/// standard (receipt-grid is the yard's own pattern).
pub fn standard_scope(pattern: &Pattern) -> Option<Scope> {
    let astm = |standard: AstmStandard| match standard {
        AstmStandard::A435 => scope::A435,
        AstmStandard::A578 => scope::A578,
    };
    match pattern {
        Pattern::ReceiptGrid { .. } | Pattern::GaugeSurvey => None,
        Pattern::AstmA435Grid { standard, .. }
        | Pattern::AstmA435Transverse { standard, .. }
        | Pattern::AstmA435Longitudinal { standard, .. } => Some(astm(*standard)),
        Pattern::En10160 { .. } => Some(scope::EN10160),
    }
}
