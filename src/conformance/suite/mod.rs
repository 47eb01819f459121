//! The SPIR-V conformance suite: every case runs modules on the device and
//! compares their images with the CPU twins. Split by what it does: the
//! comparison and case table here, the inputs, the cases per technique,
//! and the report.

mod cacao;
mod gtao;
mod half_resolution;
mod inputs;
mod kernels;
mod report;
mod ssao_hbao;

use cacao::*;
use gtao::*;
use half_resolution::*;
use inputs::*;
use kernels::*;
use report::*;
use ssao_hbao::*;

use super::support::*;
use super::{Options, Report};
use crate::ao::*;
use crate::exec::*;
use crate::exec::{ComputePipeline, SpecConstants};
use crate::gpu::Image;
use crate::graph::*;
use crate::reference::cacao as cacao_twin;
use crate::reference::cacao::f16_round;
use crate::reference::gtao as gtao_twin;
use crate::reference::normals::{decode_normal, DepthView, NormalEncoding};
use crate::reference::ssao::{unorm8, NormalBuffer};
use crate::shader::ShaderUse;
use crate::Gpu;
use ash::vk;
use glam::Vec3;
use serde_json::json;
use std::cell::RefCell;
use std::fmt::Write as _;

/// Odd on purpose: ragged 2×2 de-interleave, 8×8 blocks and workgroups.
const W: u32 = 67;
const H: u32 = 45;
const UNIT: f32 = 1.0 / 255.0;

/// One image compared with its reference.
struct Comparison {
    compared: String,
    max: f32,
    mean: f32,
    /// Bound on the mean error.
    tol_mean: f32,
    bound: Bound,
    /// Share of texels whose error exceeds the outlier threshold (0 unless
    /// the bound is `Outliers`).
    outlier_share: f32,
    /// The modules the run that produced the compared image dispatched.
    modules: Vec<ShaderUse>,
}

/// What bounds the large errors of a comparison.
#[derive(Clone, Copy)]
enum Bound {
    /// Every texel's error.
    Max(f32),
    /// At most `share` of the texels may be off by more than `over`: where
    /// a CPU chain is run from scratch, a few texels at depth discontinuities
    /// take the other side of an edge test (the GPU stores R16F rounded
    /// towards zero, which Vulkan allows) and differ by far more.
    Outliers { over: f32, share: f32 },
    /// Only the mean: raster silhouettes, where the pixel centre's ray and
    /// the rasterised triangle legitimately disagree.
    MeanOnly,
}

impl Comparison {
    /// Per-texel errors `err(got, want)`; a non-finite error counts as infinite.
    fn new(
        compared: impl Into<String>,
        got: &[f32],
        want: &[f32],
        err: impl Fn(f32, f32) -> f32,
        tol_mean: f32,
        bound: Bound,
    ) -> Self {
        assert_eq!(got.len(), want.len(), "compared images differ in size");
        let errors: Vec<f32> = got
            .iter()
            .zip(want)
            .map(|(&g, &w)| {
                let e = err(g, w);
                if e.is_finite() {
                    e
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let n = errors.len().max(1) as f32;
        let outlier_share = match bound {
            Bound::Outliers { over, .. } => errors.iter().filter(|&&e| e > over).count() as f32 / n,
            _ => 0.0,
        };
        Comparison {
            compared: compared.into(),
            max: errors.iter().copied().fold(0.0, f32::max),
            mean: errors.iter().sum::<f32>() / n,
            tol_mean,
            bound,
            outlier_share,
            modules: LAST_RUN.with(|r| r.borrow().clone()),
        }
    }

    /// Absolute difference of visibility-like values.
    fn abs(
        compared: impl Into<String>,
        got: &[f32],
        want: &[f32],
        tol_mean: f32,
        bound: Bound,
    ) -> Self {
        Self::new(compared, got, want, abs_err, tol_mean, bound)
    }

    fn pass(&self) -> bool {
        self.mean <= self.tol_mean
            && match self.bound {
                Bound::Max(t) => self.max <= t,
                Bound::Outliers { share, .. } => self.outlier_share <= share,
                Bound::MeanOnly => true,
            }
    }

    fn bound_text(&self) -> String {
        match self.bound {
            Bound::Max(t) => format!("max ≤ {t:.3e}"),
            Bound::Outliers { over, share } => format!(
                "{:.2}% over {over:.3e} (≤ {:.2}%)",
                self.outlier_share * 100.0,
                share * 100.0
            ),
            Bound::MeanOnly => "max unbounded".into(),
        }
    }

    fn bound_json(&self) -> serde_json::Value {
        match self.bound {
            Bound::Max(t) => json!({"max": json_num(t)}),
            Bound::Outliers { over, share } => json!({
                "over": json_num(over),
                "allowed_share": json_num(share),
                "share": json_num(self.outlier_share),
            }),
            Bound::MeanOnly => serde_json::Value::Null,
        }
    }
}

/// One f16 ulp, relative: GPUs may round float-to-half either way.
const F16_ULP: f32 = 1.0 / 1024.0;

fn abs_err(a: f32, b: f32) -> f32 {
    if a == b {
        0.0
    } else {
        (a - b).abs()
    }
}

/// Relative difference of distances; equal infinities (sky) agree.
fn rel_err(a: f32, b: f32) -> f32 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(1e-6)
    }
}

struct Case {
    name: &'static str,
    run: fn(&Gpu) -> Vec<Comparison>,
}

const CASES: &[Case] = &[
    Case {
        name: "linearize",
        run: linearize,
    },
    Case {
        name: "graph kernels and floor",
        run: kernels,
    },
    Case {
        name: "engine lighting (the examples')",
        run: engine_lighting,
    },
    Case {
        name: "gbuffer raster",
        run: gbuffer,
    },
    Case {
        name: "ssao",
        run: ssao,
    },
    Case {
        name: "hbao",
        run: hbao,
    },
    Case {
        name: "hbao deinterleaved",
        run: hbao_deinterleaved,
    },
    Case {
        name: "gtao",
        run: gtao,
    },
    Case {
        name: "gtao bent normals",
        run: gtao_bent,
    },
    Case {
        name: "gtao temporal",
        run: gtao_temporal,
    },
    Case {
        name: "gtao adaptive",
        run: gtao_adaptive,
    },
    Case {
        name: "cacao",
        run: cacao,
    },
    Case {
        name: "cacao half resolution",
        run: cacao_half,
    },
    Case {
        name: "half resolution",
        run: half_resolution,
    },
    Case {
        name: "cacao de-interleave round trip",
        run: cacao_round_trip,
    },
];

/// The suite must be able to fail: a module fed the wrong constants is
/// compared with the right answer and has to be caught.
fn self_check(gpu: &Gpu) {
    let a = random_f32(3, (W * H) as usize, -1.0, 1.0);
    let ia = r32f_input(gpu, "a", W, H, &a);
    let got = one_pass(
        gpu,
        "test_affine",
        &SpecConstants::new(),
        &[&ia],
        vk::Format::R32_SFLOAT,
        floats(&[2.5 + 1e-3, -1.0]),
    );
    let want: Vec<f32> = a.iter().map(|v| 2.5 * v - 1.0).collect();
    let c = Comparison::abs("self-check", &got, &want, 1e-6, Bound::Max(1e-5));
    assert!(
        !c.pass(),
        "the comparison accepted a result 1e-3 off: the suite could not fail"
    );
}

/// Runs every case on `gpu` and builds the reports; see the module docs.
pub fn run(gpu: &Gpu, options: &Options) -> crate::Result<Report> {
    let refused = |problem: String| crate::Error::InvalidInput {
        what: "conformance run",
        problem,
    };
    if !gpu.validation_enabled() {
        return Err(refused(
            "the device was made without validation, and the suite counts validation messages as failures (make it with GpuConfig::validated())".into(),
        ));
    }
    options.check()?;
    let filter = options.filter.as_deref().unwrap_or("");
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self_check(gpu)))
        .map_err(|p| refused(panic_text(p)))?;
    let results: Vec<CaseResult> = CASES
        .iter()
        .map(|c| run_case(gpu, c))
        .filter(|r| filter.is_empty() || r.used.iter().any(|u| u.module.contains(filter)))
        .collect();
    let mut rows = module_rows(&results);
    rows.retain(|m| m.module.contains(filter));
    // Every comparison's errors, exactly: a restructuring that changes no
    // algorithm must reproduce them to the bit on the same device.
    let mut snapshot = format!("device: {}\n", gpu.info().name);
    for m in &rows {
        for (r, c) in &m.checks {
            let _ = writeln!(
                snapshot,
                "{} [{}] {}: {} max {:?} mean {:?}",
                m.module,
                m.specializations.join(" "),
                r.name,
                c.compared,
                c.max,
                c.mean
            );
        }
    }
    Ok(Report {
        device: gpu.info().name.clone(),
        summary: summary(gpu, &results, &rows),
        json: report_json(gpu, &results, &rows),
        junit: report_junit(gpu, &results, &rows),
        snapshot,
        modules_total: rows.len(),
        modules_passed: rows.iter().filter(|m| m.pass()).count(),
        cases_failed: results.iter().filter(|r| !r.pass()).count(),
    })
}
