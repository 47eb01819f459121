//! Labelled grids of pictures: one row per group (a technique), one tile
//! per member (a preset), each tile named in its corner and each row at its
//! left, so a sheet reads at screen width. The contact sheet and the
//! quality tool's error sheet are both made here.

// Each example uses a different part of this file.
#![allow(dead_code)]

use crate::font;
use image::{imageops, Rgb, RgbImage};

/// Font pixels per bitmap-font pixel in titles and labels.
const SCALE: u32 = 2;
/// Height of one line of labels.
const LINE: u32 = 9 * SCALE;
const GAP: u32 = 6;
const BACKGROUND: Rgb<u8> = Rgb([24, 24, 28]);

/// One picture and the lines written on it.
pub struct Tile {
    pub lines: Vec<String>,
    pub image: RgbImage,
}

/// One titled row of tiles.
pub struct Row {
    pub title: String,
    pub tiles: Vec<Tile>,
}

/// The width tiles are scaled to: wide enough for a label, narrow enough
/// for six tiles and a title on a screen.
pub fn tile_width(image_width: u32) -> u32 {
    image_width.clamp(160, 320)
}

/// Lays out `rows` as a grid, every tile scaled to `tile_w` wide, with
/// `footer` (a legend) below; rows with fewer tiles leave their end empty.
pub fn grid(rows: &[Row], tile_w: u32, footer: Option<&RgbImage>) -> RgbImage {
    let aspect = rows
        .iter()
        .flat_map(|r| r.tiles.first())
        .map(|t| t.image.height() as f32 / t.image.width().max(1) as f32)
        .next()
        .unwrap_or(0.5625);
    // Whatever the pictures' aspect (1x16384 once made a 32 GB sheet, and
    // 320x4 drew labels over each other), a tile is at most twice as tall
    // as wide and tall enough for its labels; a picture is fitted inside,
    // its own aspect kept.
    let label_lines = rows
        .iter()
        .flat_map(|r| r.tiles.iter())
        .map(|t| t.lines.len() as u32)
        .max()
        .unwrap_or(0);
    let tile_h = ((tile_w as f32 * aspect.min(2.0)).round() as u32)
        .clamp(label_lines.max(1) * LINE + 4, 2 * tile_w.max(LINE));
    let columns = rows.iter().map(|r| r.tiles.len()).max().unwrap_or(0) as u32;
    let title_w = rows
        .iter()
        .map(|r| r.title.chars().count() as u32)
        .max()
        .unwrap_or(0)
        * 6
        * SCALE
        + 4 * SCALE;
    let width =
        (title_w + columns * (tile_w + GAP) + GAP).max(footer.map_or(0, |f| f.width() + 2 * GAP));
    let footer_h = footer.map_or(0, |f| f.height() + GAP);
    let height = rows.len() as u32 * (tile_h + GAP) + GAP + footer_h;
    let mut sheet = RgbImage::from_pixel(width, height, BACKGROUND);
    for (r, row) in rows.iter().enumerate() {
        let y = GAP + r as u32 * (tile_h + GAP);
        font::label(
            &mut sheet,
            GAP,
            y + tile_h / 2 - LINE / 2,
            SCALE,
            &row.title,
        );
        for (c, tile) in row.tiles.iter().enumerate() {
            let x = title_w + GAP + c as u32 * (tile_w + GAP);
            let (iw, ih) = (tile.image.width().max(1), tile.image.height().max(1));
            let fit = (tile_w as f32 / iw as f32).min(tile_h as f32 / ih as f32);
            let (sw, sh) = (
                ((iw as f32 * fit).round() as u32).clamp(1, tile_w),
                ((ih as f32 * fit).round() as u32).clamp(1, tile_h),
            );
            let scaled = imageops::resize(&tile.image, sw, sh, imageops::FilterType::Triangle);
            imageops::replace(
                &mut sheet,
                &scaled,
                i64::from(x + (tile_w - sw) / 2),
                i64::from(y + (tile_h - sh) / 2),
            );
            for (k, line) in tile.lines.iter().enumerate() {
                font::label(&mut sheet, x + 2, y + 2 + k as u32 * LINE, SCALE, line);
            }
        }
    }
    if let Some(f) = footer {
        let y = height - footer_h;
        imageops::replace(&mut sheet, f, i64::from(GAP), i64::from(y));
    }
    sheet
}

/// Rows of tiles grouped by the first element of each key, in order of
/// first appearance: (technique, tile) pairs become one row per technique.
pub fn rows_by<K: PartialEq + std::fmt::Display>(tiles: Vec<(K, Tile)>) -> Vec<Row> {
    let mut rows: Vec<(K, Vec<Tile>)> = Vec::new();
    for (key, tile) in tiles {
        match rows.iter_mut().find(|(k, _)| *k == key) {
            Some((_, list)) => list.push(tile),
            None => rows.push((key, vec![tile])),
        }
    }
    rows.into_iter()
        .map(|(k, tiles)| Row {
            title: k.to_string(),
            tiles,
        })
        .collect()
}

/// Signed error colours: too dark (below the truth) blue, too light
/// orange, brighter with the size of the error up to `full`.
pub fn signed_error(error: f32, full: f32) -> Rgb<u8> {
    let m = (error.abs() / full).min(1.0);
    let (r, g, b) = if error < 0.0 {
        (70.0, 150.0, 255.0)
    } else {
        (255.0, 150.0, 40.0)
    };
    Rgb([(r * m) as u8, (g * m) as u8, (b * m) as u8])
}

/// Pixels left out of the score.
pub const MASKED: Rgb<u8> = Rgb([70, 70, 70]);

/// The legend of [`signed_error`]: a bar from −full (too dark) through 0
/// to +full (too light), and the masked colour.
pub fn error_legend(full: f32, width: u32) -> RgbImage {
    let bar_w = width.clamp(240, 720);
    let mut img = RgbImage::from_pixel(bar_w, 3 * LINE + 16, BACKGROUND);
    for x in 0..bar_w {
        let e = (x as f32 / (bar_w - 1) as f32 * 2.0 - 1.0) * full;
        for y in LINE..LINE + 12 {
            img.put_pixel(x, y, signed_error(e, full));
        }
    }
    let right = |text: &str| bar_w.saturating_sub((text.chars().count() as u32 * 6 + 2) * SCALE);
    font::label(&mut img, 0, 0, SCALE, &format!("-{full} TOO DARK"));
    let light = format!("TOO LIGHT +{full}");
    font::label(&mut img, right(&light), 0, SCALE, &light);
    font::label(&mut img, bar_w / 2 - 3 * SCALE, 0, SCALE, "0");
    for y in LINE + 16..2 * LINE + 16 {
        for x in 0..12 {
            img.put_pixel(x, y, MASKED);
        }
    }
    font::label(
        &mut img,
        16,
        LINE + 16,
        SCALE,
        "MASKED: SKY AND SILHOUETTES",
    );
    font::label(
        &mut img,
        0,
        2 * LINE + 16,
        SCALE,
        "AO MINUS GROUND TRUTH (VISIBILITY)",
    );
    img
}
