//! The viewer's smoothing knob.

use vkao::ao::{AoSettings, Blur};

/// The viewer's one smoothing knob per technique (its `B` key): SSAO's
/// four blurs, GTAO's 1 to 3 denoise passes, CACAO's 0 to 4 blur passes;
/// HBAO's one bilateral blur is fixed. The viewer's own, so the technique
/// table holds only what every tool needs.
pub trait SmoothingKnob {
    fn blur_steps(&self) -> usize;
    fn blur_step(&self) -> usize;
    fn set_blur_step(&mut self, step: usize);
    fn blur_description(&self) -> String;
}

impl SmoothingKnob for AoSettings {
    /// Steps of the knob.
    fn blur_steps(&self) -> usize {
        match self {
            AoSettings::Ssao(_) => Blur::ALL.len(),
            AoSettings::Hbao(_) => 1,
            AoSettings::Gtao(_) => 3,
            AoSettings::Cacao(_) => 5,
            _ => 1,
        }
    }

    /// The current step of the smoothing control.
    fn blur_step(&self) -> usize {
        match self {
            AoSettings::Ssao(s) => Blur::ALL.iter().position(|&b| b == s.blur).unwrap_or(0),
            AoSettings::Hbao(_) => 0,
            AoSettings::Gtao(s) => s.denoise_passes.saturating_sub(1) as usize,
            AoSettings::Cacao(s) => s.blur_pass_count as usize,
            _ => 0,
        }
    }

    /// Sets the smoothing control (steps beyond `blur_steps`
    /// wrap around).
    fn set_blur_step(&mut self, step: usize) {
        let step = step % self.blur_steps();
        match self {
            AoSettings::Ssao(s) => s.blur = Blur::ALL[step],
            AoSettings::Hbao(_) => {}
            AoSettings::Gtao(s) => s.denoise_passes = step as u32 + 1,
            AoSettings::Cacao(s) => s.blur_pass_count = step as u32,
            _ => {}
        }
    }

    /// The smoothing control's state in words (`blur gaussian`,
    /// `2 denoise passes`).
    fn blur_description(&self) -> String {
        match self {
            AoSettings::Ssao(s) => format!("blur {}", s.blur.name()),
            AoSettings::Hbao(_) => "blur bilateral".into(),
            AoSettings::Gtao(s) => format!("{} denoise passes", s.denoise_passes),
            AoSettings::Cacao(s) => format!("{} blur passes", s.blur_pass_count),
            _ => "no smoothing knob".into(),
        }
    }
}
