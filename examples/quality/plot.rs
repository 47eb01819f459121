//! The quality-versus-cost plot: PSNR against GPU time for every
//! configuration, coloured by technique, with the frontier (the best score
//! at each cost) drawn through, as SVG a browser or the README shows.

use std::fmt::Write as _;

/// One configuration's point.
pub struct Point {
    pub technique: String,
    pub preset: String,
    pub gpu_ms: f64,
    pub psnr_db: f64,
}

const W: f64 = 860.0;
const H: f64 = 520.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 170.0;
const TOP: f64 = 50.0;
const BOTTOM: f64 = 60.0;

fn colour(technique: &str) -> &'static str {
    match technique {
        "ssao" => "#4e79a7",
        "hbao" => "#f28e2b",
        "gtao" => "#59a14f",
        "cacao" => "#e15759",
        _ => "#7f7f7f",
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A round step for about `ticks` ticks over `span`. A span under one
/// unit (every score equal, say) is drawn as one: a step from a span of
/// zero was 1e-9 dB, and the ticks of a 1 dB axis at that step filled
/// memory.
fn step(span: f64, ticks: f64) -> f64 {
    let span = if span.is_finite() { span.max(1.0) } else { 1.0 };
    let raw = span / ticks;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag)
}

/// The plot of `points`, with the trivial answer's PSNR as a dashed line.
pub fn svg(title: &str, points: &[Point], baseline_db: f64) -> String {
    let x0 = 0.0f64;
    let mut x1 = 0.0f64;
    let (mut y0, mut y1) = (baseline_db, baseline_db);
    // A point that is not a number has no place on the axes.
    let points: Vec<&Point> = points
        .iter()
        .filter(|p| p.gpu_ms.is_finite() && p.psnr_db.is_finite())
        .collect();
    let points = points.as_slice();
    for p in points {
        x1 = x1.max(p.gpu_ms);
        y0 = y0.min(p.psnr_db);
        y1 = y1.max(p.psnr_db);
    }
    let xs = step(x1 - x0, 6.0);
    x1 = (x1 / xs).ceil() * xs;
    let ys = step(y1 - y0, 6.0);
    y0 = (y0 / ys).floor() * ys;
    y1 = (y1 / ys).ceil() * ys;
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let px = |x: f64| LEFT + (x - x0) / (x1 - x0) * (W - LEFT - RIGHT);
    let py = |y: f64| H - BOTTOM - (y - y0) / (y1 - y0) * (H - TOP - BOTTOM);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        escape(title)
    );
    // Grid and ticks.
    let mut x = x0;
    while x <= x1 + xs * 0.01 {
        let _ = writeln!(
            s,
            r##"<line x1="{0:.1}" y1="{1}" x2="{0:.1}" y2="{2}" stroke="#ddd"/><text x="{0:.1}" y="{3}" text-anchor="middle">{4}</text>"##,
            px(x),
            TOP,
            H - BOTTOM,
            H - BOTTOM + 18.0,
            (x * 1000.0).round() / 1000.0
        );
        x += xs;
    }
    let mut y = y0;
    while y <= y1 + ys * 0.01 {
        let _ = writeln!(
            s,
            r##"<line x1="{0}" y1="{1:.1}" x2="{2}" y2="{1:.1}" stroke="#ddd"/><text x="{3}" y="{4:.1}" text-anchor="end">{5}</text>"##,
            LEFT,
            py(y),
            W - RIGHT,
            LEFT - 6.0,
            py(y) + 4.0,
            (y * 100.0).round() / 100.0
        );
        y += ys;
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">GPU time per frame (ms)</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        H - 16.0
    );
    let _ = writeln!(
        s,
        r#"<text x="18" y="{0}" text-anchor="middle" transform="rotate(-90 18 {0})">PSNR against the ray-traced ground truth (dB)</text>"#,
        (TOP + H - BOTTOM) / 2.0
    );
    let _ = writeln!(
        s,
        r##"<line x1="{0}" y1="{1:.1}" x2="{2}" y2="{1:.1}" stroke="#999" stroke-dasharray="5 4"/><text x="{3}" y="{4:.1}" fill="#666">visibility 1</text>"##,
        LEFT,
        py(baseline_db),
        W - RIGHT,
        W - RIGHT + 6.0,
        py(baseline_db) + 4.0
    );
    // The frontier: by cost, each point that beats every cheaper one.
    let mut order: Vec<&Point> = points.to_vec();
    order.sort_by(|a, b| a.gpu_ms.total_cmp(&b.gpu_ms));
    let mut best = f64::NEG_INFINITY;
    let mut frontier = Vec::new();
    for p in order {
        if p.psnr_db > best {
            best = p.psnr_db;
            frontier.push(format!("{:.1},{:.1}", px(p.gpu_ms), py(p.psnr_db)));
        }
    }
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#333" stroke-width="1.5"/>"##,
        frontier.join(" ")
    );
    for p in points {
        let _ = writeln!(
            s,
            r#"<circle cx="{:.1}" cy="{:.1}" r="5" fill="{}"><title>{}:{} {:.2} dB, {:.3} ms</title></circle><text x="{:.1}" y="{:.1}" font-size="10">{}</text>"#,
            px(p.gpu_ms),
            py(p.psnr_db),
            colour(&p.technique),
            escape(&p.technique),
            escape(&p.preset),
            p.psnr_db,
            p.gpu_ms,
            px(p.gpu_ms) + 7.0,
            py(p.psnr_db) - 5.0,
            escape(&p.preset)
        );
    }
    // Legend.
    let mut seen: Vec<&str> = Vec::new();
    for p in points {
        if !seen.contains(&p.technique.as_str()) {
            seen.push(&p.technique);
        }
    }
    for (i, t) in seen.iter().enumerate() {
        let y = TOP + 10.0 + i as f64 * 20.0;
        let _ = writeln!(
            s,
            r#"<circle cx="{}" cy="{y}" r="5" fill="{}"/><text x="{}" y="{}">{}</text>"#,
            W - RIGHT + 20.0,
            colour(t),
            W - RIGHT + 30.0,
            y + 4.0,
            escape(t)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}">line: the frontier</text>"#,
        W - RIGHT + 14.0,
        TOP + 16.0 + seen.len() as f64 * 20.0
    );
    s.push_str("</svg>\n");
    s
}
