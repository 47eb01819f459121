//! Which definition of ambient occlusion a look is calibrated to.

/// How much an occluder at distance t counts within the radius R: the two
/// definitions of ambient occlusion the quality tool traces. They differ in
/// how dark the same geometry is (the quadratic one is lighter), so a
/// technique's final contrast is calibrated to one of them
/// ([`AoSettings::calibrate_for`](crate::ao::AoSettings::calibrate_for)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Falloff {
    /// 1 up to R, 0 beyond: a ray of length R, as XeGTAO's own ray-traced
    /// reference defines ambient occlusion. The presets are calibrated to
    /// this one.
    #[default]
    Hard,
    /// 1 − (t/R)²: an occluder touching the point counts fully, one at R
    /// not at all (HBAO's falloff; vkao's first tracer's definition).
    Quadratic,
}

impl Falloff {
    /// Both, in the order tools list them.
    pub const ALL: [Falloff; 2] = [Falloff::Hard, Falloff::Quadratic];

    /// Its name on a command line.
    pub fn name(self) -> &'static str {
        match self {
            Falloff::Hard => "hard",
            Falloff::Quadratic => "quadratic",
        }
    }
}

impl std::fmt::Display for Falloff {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Falloff {
    type Err = crate::error::Error;
    fn from_str(s: &str) -> crate::error::Result<Self> {
        super::parse_named(s, &Falloff::ALL, Falloff::name, "falloff")
    }
}
