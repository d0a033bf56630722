//! Noise profiles standing for the paper's test conditions (Table 4): steel plate at 2, 240, 886
//! and 1708 lux, white paper, polished aluminium.
//!
//! Two families share the names of those conditions:
//! - **stereo** (the default, e.g. `steel-240lux`): what a D435 computing depth by stereo matching
//!   does. The depth error still follows Intel's law RMS = Z²·subpixel/(f·B) (Grunnet-Jepsen et
//!   al., *Tuning depth cameras for best performance*, Intel white paper; B = 50 mm), but as a
//!   spatially correlated field (a matching window sees neighbouring pixels alike), the nearer
//!   surface bleeds into the farther one at a depth step by about half the matching window ("edge
//!   fattening"), the surface has holes in blobs (mill scale, wet spots), and the side of a step
//!   the right imager cannot see has no depth (the occlusion band; the image's left band too).
//!   The parameters the literature does not give (correlation length, fattening, holes) are fitted
//!   so that the paper's own algorithm (`mode: paper`) reproduces Table 4 and Section IV.B: see
//!   each profile and `docs/localization.md`.
//! - **per-pixel** (`steel-240lux-per-pixel`, …): the error independent per pixel, with mixed
//!   plate/floor pixels at edges. No stereo camera looks like this; it is kept as a stress case.

/// How stereo matching shapes the error, on top of the noise level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stereo {
    /// Length at which the depth error's autocorrelation falls to 1/e, pixels.
    pub correlation_px: f64,
    /// Share of the error variance independent per pixel (the rest is correlated).
    pub white: f64,
    /// How far the nearer surface bleeds into the farther one at a step, pixels (fractions are
    /// dithered from row to row).
    pub fattening_px: f64,
    /// How much the fattening varies along an edge (standard deviation, pixels; correlated
    /// over `correlation_px`): the window sees more or less texture on either side.
    pub fattening_jitter_px: f64,
    /// Share of the plate surface with no depth, in blobs.
    pub hole_fraction: f64,
    /// Size of those blobs on the plate, m.
    pub hole_size: f64,
    /// Whether the pixels the right imager cannot see have no depth (the band left of a nearer
    /// surface and the image's left band, as the D435's left-referenced depth has).
    pub occlusion: bool,
}

impl Stereo {
    /// No stereo effects: the per-pixel model.
    pub const NONE: Stereo = Stereo {
        correlation_px: 0.0,
        white: 1.0,
        fattening_px: 0.0,
        fattening_jitter_px: 0.0,
        hole_fraction: 0.0,
        hole_size: 0.0,
        occlusion: false,
    };
}

/// The noise of one test condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    /// Name, as used on the command line.
    pub name: &'static str,
    /// Stereo subpixel disparity error (RMS, pixels).
    pub subpixel: f64,
    /// Probability a pixel has no depth, at normal incidence.
    pub dropout: f64,
    /// Extra dropout at grazing incidence (added as the incidence passes 50° to 70°).
    pub grazing_dropout: f64,
    /// Probability a pixel beside a plate edge is a mixed plate/floor depth.
    pub flying: f64,
    /// Probability of a false specular return at grazing incidence.
    pub specular: f64,
    /// Furthest depth the camera reports, m.
    pub max_range: f64,
    /// How the error is shaped by stereo matching.
    pub stereo: Stereo,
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
        stereo: Stereo::NONE,
    };

    /// Probability of no depth at this incidence.
    pub fn dropout_at(&self, cos_incidence: f64) -> f64 {
        self.dropout + self.grazing_dropout * grazing(cos_incidence)
    }

    /// Probability of a false specular return at this incidence.
    pub fn specular_at(&self, cos_incidence: f64) -> f64 {
        self.specular * (0.25 + 0.75 * grazing(cos_incidence))
    }

    /// This profile with the edge fattening set to `px` (for sweeps and calibration tests).
    pub fn with_fattening(self, px: f64) -> Profile {
        Profile {
            stereo: Stereo {
                fattening_px: px,
                ..self.stereo
            },
            ..self
        }
    }

    /// True for a per-pixel (stress) profile.
    pub fn per_pixel(&self) -> bool {
        self.stereo == Stereo::NONE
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

/// The stereo shaping of the calibrated steel profiles (fitted, see the module doc): error
/// correlated over 2 px with a fifth of its variance per pixel, the plate bled 1 px into the
/// floor with a 1.2 px jitter along the edge, 0.2 % of the surface in 20 mm holes.
const STEEL: Stereo = Stereo {
    correlation_px: 2.0,
    white: 0.2,
    fattening_px: 1.0,
    fattening_jitter_px: 1.2,
    hole_fraction: 0.002,
    hole_size: 0.02,
    occlusion: true,
};

/// Every named profile: the calibrated stereo ones first, then their per-pixel stress cases.
/// The subpixel figures are Intel's ordinary range (0.05–0.1) ordered as Table 4's noise is,
/// 2 lux far outside it (the projector alone lights the plate).
pub const PROFILES: [Profile; 12] = [
    Profile {
        name: "steel-2lux",
        subpixel: 0.14,
        dropout: 0.01,
        grazing_dropout: 0.05,
        flying: 0.0,
        specular: 0.0,
        max_range: 6.0,
        stereo: Stereo {
            // Fitted to Table 4's 8.0 mm for the paper's algorithm: 4 px gives 5.8–7.4 mm over
            // seeds 1–4 (3.5 px gave 5.6–6.6, at or under white paper's on some seeds, where
            // Table 4 has it 1.5 mm above). The robust mode refuses about half the frames here.
            fattening_jitter_px: 4.0,
            hole_fraction: 0.01,
            ..STEEL
        },
    },
    Profile {
        name: "steel-240lux",
        subpixel: 0.08,
        dropout: 0.002,
        grazing_dropout: 0.02,
        flying: 0.0,
        specular: 0.0,
        max_range: 6.0,
        stereo: STEEL,
    },
    Profile {
        name: "steel-886lux",
        subpixel: 0.06,
        dropout: 0.002,
        grazing_dropout: 0.02,
        flying: 0.0,
        specular: 0.0,
        max_range: 6.0,
        stereo: Stereo {
            fattening_jitter_px: 0.8,
            ..STEEL
        },
    },
    Profile {
        name: "steel-1708lux",
        subpixel: 0.07,
        dropout: 0.004,
        grazing_dropout: 0.03,
        flying: 0.0,
        specular: 0.0,
        max_range: 6.0,
        stereo: Stereo {
            fattening_jitter_px: 1.0,
            ..STEEL
        },
    },
    Profile {
        name: "paper-210lux",
        subpixel: 0.10,
        dropout: 0.005,
        grazing_dropout: 0.06,
        flying: 0.0,
        specular: 0.01,
        max_range: 6.0,
        stereo: Stereo {
            fattening_jitter_px: 2.2,
            ..STEEL
        },
    },
    Profile {
        name: "aluminium-218lux",
        subpixel: 0.10,
        dropout: 0.15,
        grazing_dropout: 0.75,
        flying: 0.0,
        specular: 0.30,
        max_range: 6.0,
        stereo: Stereo {
            hole_fraction: 0.05,
            ..STEEL
        },
    },
    Profile {
        name: "steel-2lux-per-pixel",
        subpixel: 0.14,
        dropout: 0.05,
        grazing_dropout: 0.05,
        flying: 0.5,
        specular: 0.0,
        max_range: 6.0,
        stereo: Stereo::NONE,
    },
    Profile {
        name: "steel-240lux-per-pixel",
        subpixel: 0.08,
        dropout: 0.01,
        grazing_dropout: 0.02,
        flying: 0.3,
        specular: 0.0,
        max_range: 6.0,
        stereo: Stereo::NONE,
    },
    Profile {
        name: "steel-886lux-per-pixel",
        subpixel: 0.07,
        dropout: 0.01,
        grazing_dropout: 0.02,
        flying: 0.3,
        specular: 0.0,
        max_range: 6.0,
        stereo: Stereo::NONE,
    },
    Profile {
        name: "steel-1708lux-per-pixel",
        subpixel: 0.09,
        dropout: 0.02,
        grazing_dropout: 0.03,
        flying: 0.3,
        specular: 0.0,
        max_range: 6.0,
        stereo: Stereo::NONE,
    },
    Profile {
        name: "paper-210lux-per-pixel",
        subpixel: 0.10,
        dropout: 0.03,
        grazing_dropout: 0.06,
        flying: 0.4,
        specular: 0.01,
        max_range: 6.0,
        stereo: Stereo::NONE,
    },
    Profile {
        name: "aluminium-218lux-per-pixel",
        subpixel: 0.10,
        dropout: 0.15,
        grazing_dropout: 0.75,
        flying: 0.5,
        specular: 0.30,
        max_range: 6.0,
        stereo: Stereo::NONE,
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

/// The calibrated (stereo) profiles, the paper's conditions.
pub fn calibrated() -> impl Iterator<Item = Profile> {
    PROFILES.into_iter().filter(|p| !p.per_pixel())
}
