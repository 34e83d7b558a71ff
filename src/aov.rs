//! The passes (AOVs) a render can produce, their EXR channel names and types.

use serde::Deserialize;

/// One pass of a render.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Aov {
    /// Final colour and coverage: `R,G,B,A` (half).
    Beauty,
    /// Ambient + diffuse + specular at the first hit, shadows applied: `direct.*`.
    Direct,
    /// Reflected term at the first hit (times its colour): `reflection.*`.
    Reflection,
    /// Transmitted term at the first hit (times its colour): `transmission.*`.
    Transmission,
    /// Fraction of the first hit's direct light that occluders block: `shadow.Y`.
    Shadow,
    /// World-space shading normal, signed: `N.X,N.Y,N.Z` (float).
    #[serde(rename = "N")]
    Normal,
    /// Distance along the camera ray: `Z` (float).
    #[serde(rename = "Z")]
    Depth,
    /// Diffuse colour kd at the first hit: `albedo.*`.
    Albedo,
    /// Diffuse part of the direct light (no ambient): `diffuse_direct.*`.
    DiffuseDirect,
    /// Specular part of the direct light: `specular_direct.*`.
    SpecularDirect,
}

/// Z written where the camera ray hits nothing: finite so every reader copes, far
/// beyond any scene (half cannot hold it, which is why Z is always float).
pub const DEPTH_BACKGROUND: f32 = 1.0e10;

impl Aov {
    /// Every pass, in file order.
    pub const ALL: [Aov; 10] = [
        Aov::Beauty,
        Aov::Direct,
        Aov::Reflection,
        Aov::Transmission,
        Aov::Shadow,
        Aov::Normal,
        Aov::Depth,
        Aov::Albedo,
        Aov::DiffuseDirect,
        Aov::SpecularDirect,
    ];

    /// The name used in job files and file names.
    pub fn name(self) -> &'static str {
        match self {
            Aov::Beauty => "beauty",
            Aov::Direct => "direct",
            Aov::Reflection => "reflection",
            Aov::Transmission => "transmission",
            Aov::Shadow => "shadow",
            Aov::Normal => "N",
            Aov::Depth => "Z",
            Aov::Albedo => "albedo",
            Aov::DiffuseDirect => "diffuse_direct",
            Aov::SpecularDirect => "specular_direct",
        }
    }

    /// The EXR channels of the pass.
    pub fn channels(self) -> &'static [&'static str] {
        match self {
            Aov::Beauty => &["R", "G", "B", "A"],
            Aov::Direct => &["direct.R", "direct.G", "direct.B"],
            Aov::Reflection => &["reflection.R", "reflection.G", "reflection.B"],
            Aov::Transmission => &["transmission.R", "transmission.G", "transmission.B"],
            Aov::Shadow => &["shadow.Y"],
            Aov::Normal => &["N.X", "N.Y", "N.Z"],
            Aov::Depth => &["Z"],
            Aov::Albedo => &["albedo.R", "albedo.G", "albedo.B"],
            Aov::DiffuseDirect => &["diffuse_direct.R", "diffuse_direct.G", "diffuse_direct.B"],
            Aov::SpecularDirect => &["specular_direct.R", "specular_direct.G", "specular_direct.B"],
        }
    }

    /// True if the pass is stored as 32-bit float (geometry), false for half (colour).
    pub fn is_float(self) -> bool {
        matches!(self, Aov::Normal | Aov::Depth)
    }

    fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// A set of passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PassSet(u16);

impl PassSet {
    /// Only the beauty.
    pub const BEAUTY: PassSet = PassSet(1);

    /// Every pass.
    pub fn all() -> Self {
        Aov::ALL.iter().copied().collect()
    }

    /// True if `aov` is in the set.
    #[inline]
    pub fn contains(self, aov: Aov) -> bool {
        self.0 & aov.bit() != 0
    }

    /// Adds a pass.
    pub fn insert(&mut self, aov: Aov) {
        self.0 |= aov.bit();
    }

    /// The passes in file order.
    pub fn iter(self) -> impl Iterator<Item = Aov> {
        Aov::ALL.into_iter().filter(move |a| self.contains(*a))
    }

    /// True if anything beyond the beauty is asked for.
    #[inline]
    pub fn needs_breakdown(self) -> bool {
        self.0 & !Aov::Beauty.bit() != 0
    }
}

impl FromIterator<Aov> for PassSet {
    fn from_iter<I: IntoIterator<Item = Aov>>(iter: I) -> Self {
        let mut set = PassSet::default();
        for aov in iter {
            set.insert(aov);
        }
        set
    }
}
