//! How normals reach the AO passes: rebuilt from depth at a quality, or read
//! from the engine's buffer in its encoding. The shaders' NORMAL_MODE
//! constant takes these values; the CPU twins read the same enums.

/// How normals are rebuilt from depth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NormalQuality {
    /// Derivatives within each 2×2 quad, as hardware ddx/ddy give them.
    Low,
    /// Per axis, the neighbour nearer in depth.
    #[default]
    Medium,
    /// Per axis, the side whose depth extrapolates best: |2·d1 − d2 − d0|.
    High,
}

impl NormalQuality {
    /// Every quality, for loops and parsing.
    pub const ALL: [NormalQuality; 3] = [
        NormalQuality::Low,
        NormalQuality::Medium,
        NormalQuality::High,
    ];

    /// The lower-case name used on command lines.
    pub fn name(self) -> &'static str {
        match self {
            NormalQuality::Low => "low",
            NormalQuality::Medium => "medium",
            NormalQuality::High => "high",
        }
    }

    /// The value the shaders' NORMAL_MODE constant takes.
    pub fn shader_mode(self) -> i32 {
        match self {
            NormalQuality::Low => 0,
            NormalQuality::Medium => 1,
            NormalQuality::High => 2,
        }
    }
}

impl std::str::FromStr for NormalQuality {
    type Err = crate::error::Error;
    fn from_str(s: &str) -> crate::error::Result<Self> {
        crate::ao::parse_named(
            s,
            &NormalQuality::ALL,
            NormalQuality::name,
            "normal quality",
        )
    }
}

/// How an engine's normal buffer encodes normals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NormalEncoding {
    /// xyz stored as is (RGBA16F, RGBA32F).
    Raw,
    /// xyz · 0.5 + 0.5 in UNORM channels (RGB10A2, RGBA8).
    Unorm,
    /// Octahedral in SNORM channels (RG16 SNORM).
    OctahedralSnorm,
    /// Octahedral mapped to [0, 1] (RG16 UNORM).
    OctahedralUnorm,
}

impl NormalEncoding {
    /// The value the shaders' NORMAL_MODE constant takes.
    pub fn shader_mode(self) -> i32 {
        match self {
            NormalEncoding::Raw => 0,
            NormalEncoding::Unorm => 1,
            NormalEncoding::OctahedralSnorm => 2,
            NormalEncoding::OctahedralUnorm => 3,
        }
    }
}
