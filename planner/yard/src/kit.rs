//! What a crawler's kit can inspect, as it announces it when it joins, and what a plate's
//! mission needs of it: the office gives a plate only to a crawler whose kit covers the need,
//! and says why not when one does not.

use serde::{Deserialize, Serialize};

/// A crawler's kit: `planner yard join --kit FILE` (YAML); every field has a default that a
/// simulated crawler meets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kit {
    /// Probe back ends it carries (`sim-ut`, `cygnus`, `peak`, a plugin's name).
    pub probes: Vec<String>,
    /// Acceptance standards its operator is qualified for (`en10160`, `a578`, `a435`).
    pub standards: Vec<String>,
    /// Plate thickness it can inspect, mm (the camera must see the edge; the probe's range).
    pub min_thickness_mm: f64,
    /// See `min_thickness_mm`.
    pub max_thickness_mm: f64,
    /// Longest plate its tether reaches along, mm.
    pub max_length_mm: f64,
    /// Widest plate, mm.
    pub max_width_mm: f64,
}

impl Default for Kit {
    fn default() -> Kit {
        Kit {
            probes: vec!["sim-ut".into()],
            standards: vec!["en10160".into(), "a578".into(), "a435".into()],
            min_thickness_mm: 6.0,
            max_thickness_mm: 150.0,
            max_length_mm: 12_000.0,
            max_width_mm: 4_000.0,
        }
    }
}

/// What a plate's mission asks of a kit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Needs {
    /// The probe back end the mission names.
    pub probe: String,
    /// Its acceptance standard.
    pub standard: String,
    /// The plate, mm.
    pub length_mm: f64,
    /// The plate, mm.
    pub width_mm: f64,
    /// The plate, mm.
    pub thickness_mm: f64,
}

impl Kit {
    /// Why this kit cannot inspect that plate, or `None` when it can.
    pub fn refuses(&self, n: &Needs) -> Option<String> {
        if !self.probes.iter().any(|p| p == &n.probe) {
            return Some(format!(
                "needs the {} probe (kit: {})",
                n.probe,
                self.probes.join(", ")
            ));
        }
        if !self.standards.iter().any(|s| s == &n.standard) {
            return Some(format!(
                "needs {} (kit: {})",
                n.standard,
                self.standards.join(", ")
            ));
        }
        if n.thickness_mm < self.min_thickness_mm || n.thickness_mm > self.max_thickness_mm {
            return Some(format!(
                "{} mm thick, outside the kit's {}–{} mm",
                n.thickness_mm, self.min_thickness_mm, self.max_thickness_mm
            ));
        }
        if n.length_mm > self.max_length_mm || n.width_mm > self.max_width_mm {
            return Some(format!(
                "{} × {} mm, beyond the kit's {} × {} mm",
                n.length_mm, n.width_mm, self.max_length_mm, self.max_width_mm
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn needs() -> Needs {
        Needs {
            probe: "sim-ut".into(),
            standard: "en10160".into(),
            length_mm: 2000.0,
            width_mm: 1000.0,
            thickness_mm: 12.0,
        }
    }

    #[test]
    fn a_kit_says_why_it_cannot_inspect_a_plate() {
        let k = Kit::default();
        assert_eq!(k.refuses(&needs()), None);
        let mut n = needs();
        n.probe = "cygnus".into();
        assert!(k.refuses(&n).unwrap().contains("cygnus probe"));
        let mut n = needs();
        n.thickness_mm = 200.0;
        assert!(k.refuses(&n).unwrap().contains("200 mm thick"));
        let mut n = needs();
        n.length_mm = 13_000.0;
        assert!(k.refuses(&n).unwrap().contains("13000 × 1000 mm"));
        let k: Kit = serde_yaml::from_str("probes: [cygnus]\nstandards: [a578]\n").unwrap();
        assert!(k.refuses(&needs()).unwrap().contains("sim-ut"));
        assert!(serde_yaml::from_str::<Kit>("probe: [x]\n").is_err());
    }
}
