//! SVG → PNG with resvg, using only the bundled DejaVu Sans (never the system's fonts), so
//! the same SVG gives the same PNG bytes on every machine.

use std::sync::{Arc, OnceLock};

use resvg::{tiny_skia, usvg};

use super::font::{FONT_DATA, FONT_FAMILY};

/// The font database: the bundled font and nothing else. Every generic family maps to it.
fn fontdb() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT_DATA.to_vec());
        let family = FONT_FAMILY;
        db.set_serif_family(family);
        db.set_sans_serif_family(family);
        db.set_monospace_family(family);
        db.set_cursive_family(family);
        db.set_fantasy_family(family);
        Arc::new(db)
    })
    .clone()
}

/// usvg options that resolve text against the bundled font only and never touch the disk.
fn options() -> usvg::Options<'static> {
    let mut opt = usvg::Options { font_family: FONT_FAMILY.to_string(), fontdb: fontdb(), ..usvg::Options::default() };
    // No <image> in our charts; refuse external/data images so parsing never reads files.
    opt.image_href_resolver = usvg::ImageHrefResolver { resolve_data: Box::new(|_, _, _| None), resolve_string: Box::new(|_, _| None) };
    opt
}

/// Parses an SVG with the same options `svg_to_png` uses (tests use this to check validity).
pub(crate) fn parse(svg: &str) -> Result<usvg::Tree, String> {
    usvg::Tree::from_str(svg, &options()).map_err(|e| format!("invalid SVG: {e}"))
}

/// Rasterises `svg` at `scale` (1.0 = one pixel per SVG user unit) and returns PNG bytes.
/// The image is `ceil(width × scale) × ceil(height × scale)` pixels.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, String> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(format!("scale must be a positive number, got {scale}"));
    }
    let tree = parse(svg)?;
    let size = tree.size();
    let w = (size.width() * scale).ceil();
    let h = (size.height() * scale).ceil();
    if !(w >= 1.0 && h >= 1.0 && w <= 32768.0 && h <= 32768.0) {
        return Err(format!("image size {w}x{h} px is out of range"));
    }
    let (w, h) = (w as u32, h as u32);
    let mut pixmap = tiny_skia::Pixmap::new(w, h).ok_or_else(|| format!("cannot allocate a {w}x{h} px image"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    render_bands(&tree, scale, w, h, bands_for(w, h), pixmap.data_mut())?;
    pixmap.encode_png().map_err(|e| format!("PNG encoding failed: {e}"))
}

/// How many horizontal bands to render in parallel: a fixed function of the image size (never
/// of the machine's core count), so the bytes do not depend on where they were made.
fn bands_for(w: u32, h: u32) -> u32 {
    if (w as u64) * (h as u64) >= 1_000_000 {
        (h / 64).clamp(1, 8)
    } else {
        1
    }
}

/// Renders `tree` at `scale` into `data` (a `w`×`h` RGBA pixmap), in `bands` horizontal bands
/// rendered in parallel. Each band renders the whole tree shifted up by a whole number of
/// pixels into its own rows; shifts by whole pixels are exact in f32, so the result equals a
/// single full render.
pub(crate) fn render_bands(tree: &usvg::Tree, scale: f32, w: u32, h: u32, bands: u32, data: &mut [u8]) -> Result<(), String> {
    use rayon::prelude::*;
    let bands = bands.clamp(1, h.max(1));
    let rows_per = h.div_ceil(bands) as usize;
    let stride = w as usize * 4;
    data.par_chunks_mut(rows_per * stride).enumerate().try_for_each(|(i, chunk)| {
        let rows = (chunk.len() / stride) as u32;
        let mut band = tiny_skia::PixmapMut::from_bytes(chunk, w, rows).ok_or_else(|| "cannot make an image band".to_string())?;
        let offset = (i * rows_per) as f32;
        let ts = tiny_skia::Transform::from_row(scale, 0.0, 0.0, scale, 0.0, -offset);
        resvg::render(tree, ts, &mut band);
        Ok(())
    })
}
