//! Noise profiles standing for the paper's test conditions (Table 4): steel plate at 2, 240, 886
//! and 1708 lux, white paper, polished aluminium.
//!
//! Depth noise follows the stereo model RMS = Z²·subpixel/(f·baseline) (baseline 50 mm). The
//! other figures (dropout, mixed pixels at edges, angle-dependent loss and false specular
//! returns on polished metal) are set so that the rendered frames show what the paper saw: noisier
//! and patchier in very low light and on paper, and on aluminium large gaps at grazing angles
//! (0.5 < x < 0.8 m ahead) with confident wrong depths.

/// The noise of one test condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    /// Name, as used on the command line.
    pub name: &'static str,
    /// Stereo subpixel disparity error.
    pub subpixel: f64,
    /// Probability a pixel has no depth, at normal incidence.
    pub dropout: f64,
    /// Extra dropout at grazing incidence (added as the incidence passes 50° to 70°).
    pub grazing_dropout: f64,
    /// Probability a pixel on a plate edge is a mixed plate/floor depth.
    pub flying: f64,
    /// Probability of a false specular return at grazing incidence.
    pub specular: f64,
    /// Furthest depth the camera reports, m.
    pub max_range: f64,
}

impl Profile {
    /// No noise at all (depth still quantised to the depth unit).
    pub const EXACT: Profile = Profile {
        name: "exact",
        subpixel: 0.0,
        dropout: 0.0,
        grazing_dropout: 0.0,
        flying: 0.0,
        specular: 0.0,
        max_range: 10.0,
    };

    /// Probability of no depth at this incidence.
    pub fn dropout_at(&self, cos_incidence: f64) -> f64 {
        self.dropout + self.grazing_dropout * grazing(cos_incidence)
    }

    /// Probability of a false specular return at this incidence.
    pub fn specular_at(&self, cos_incidence: f64) -> f64 {
        self.specular * (0.25 + 0.75 * grazing(cos_incidence))
    }
}

/// How grazing an incidence is: 0 below 50°, 1 beyond 70°, smooth between (on the cosine,
/// which is cheaper per pixel than the angle and as good a ramp).
pub fn grazing(cos_incidence: f64) -> f64 {
    const COS_50: f64 = 0.642_787_609_686_539_3;
    const COS_70: f64 = 0.342_020_143_325_668_7;
    let t = ((COS_50 - cos_incidence) / (COS_50 - COS_70)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Every named profile.
pub const PROFILES: [Profile; 6] = [
    Profile {
        name: "steel-2lux",
        subpixel: 0.14,
        dropout: 0.05,
        grazing_dropout: 0.05,
        flying: 0.5,
        specular: 0.0,
        max_range: 6.0,
    },
    Profile {
        name: "steel-240lux",
        subpixel: 0.08,
        dropout: 0.01,
        grazing_dropout: 0.02,
        flying: 0.3,
        specular: 0.0,
        max_range: 6.0,
    },
    Profile {
        name: "steel-886lux",
        subpixel: 0.07,
        dropout: 0.01,
        grazing_dropout: 0.02,
        flying: 0.3,
        specular: 0.0,
        max_range: 6.0,
    },
    Profile {
        name: "steel-1708lux",
        subpixel: 0.09,
        dropout: 0.02,
        grazing_dropout: 0.03,
        flying: 0.3,
        specular: 0.0,
        max_range: 6.0,
    },
    Profile {
        name: "paper-210lux",
        subpixel: 0.10,
        dropout: 0.03,
        grazing_dropout: 0.06,
        flying: 0.4,
        specular: 0.01,
        max_range: 6.0,
    },
    Profile {
        name: "aluminium-218lux",
        subpixel: 0.10,
        dropout: 0.15,
        grazing_dropout: 0.75,
        flying: 0.5,
        specular: 0.30,
        max_range: 6.0,
    },
];

/// The profile called `name`.
pub fn by_name(name: &str) -> Option<Profile> {
    PROFILES.iter().copied().find(|p| p.name == name)
}

/// The profile names, for messages.
pub fn names() -> Vec<&'static str> {
    PROFILES.iter().map(|p| p.name).collect()
}
