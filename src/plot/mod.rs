//! Charts for study reports: line charts and parallel-coordinates plots written as SVG by our
//! own small writer, and rasterised to PNG with resvg.
//!
//! Text is set in DejaVu Sans, which is bundled (`assets/fonts/`) and embedded in the binary;
//! resvg is given that font and nothing else (no system font is ever looked up), so a chart
//! renders to the same PNG bytes on every machine, including one without fonts installed.
//! Output is deterministic: the same input gives the same SVG and PNG bytes.
//!
//! ```no_run
//! use rdaa::plot::{line_chart_svg, svg_to_png, LineChart, Series};
//! let chart = LineChart {
//!     title: "Hover power".into(),
//!     x_label: "Thrust (N)".into(),
//!     y_label: "Power (W)".into(),
//!     series: vec![Series::new("ideal", vec![(0.0, 0.0), (10.0, 120.0), (20.0, 340.0)])],
//!     ..LineChart::default()
//! };
//! let svg = line_chart_svg(&chart, 800, 500);
//! let png = svg_to_png(&svg, 2.0).unwrap();
//! std::fs::write("hover.png", png).unwrap();
//! ```

mod chart;
mod clip;
mod font;
mod labels;
mod parallel;
mod raster;
mod stack;
mod svg;
mod ticks;

pub use chart::{line_chart_svg, Annotation, Legend, LineChart, Series, Style, PALETTE};
pub use font::{clip_chars, fit_text, text_width, FONT_FAMILY, MAX_TEXT_CHARS};
pub use parallel::{parallel_coordinates_svg, Axis, ParallelCoordinates, Scale, AUTO_LOG_RATIO, MAX_BASE_LINES};
pub use raster::svg_to_png;
pub use stack::{stacked_svg, Stacked, Table};
pub use svg::escape as escape_xml;
pub use ticks::{compact, group_thousands, log_ticks, nice_step, nice_ticks, ordinal, tick_labels};

#[cfg(test)]
mod tests {
    use super::*;

    /// Width and height from a PNG's IHDR chunk (bytes 16..24, big-endian).
    fn png_size(png: &[u8]) -> (u32, u32) {
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
        assert_eq!(&png[12..16], b"IHDR");
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        (w, h)
    }

    fn sample_chart() -> LineChart {
        let xs: Vec<f64> = (0..=40).map(|i| i as f64 * 0.25).collect();
        LineChart {
            title: "Sample <chart> & \"quotes\"".into(),
            x_label: "x (m)".into(),
            y_label: "y (N/m^2)".into(),
            x_range: None,
            y_range: None,
            series: vec![
                Series::new("sin", xs.iter().map(|&x| (x, x.sin())).collect()),
                Series {
                    label: "cos, dashed".into(),
                    points: xs.iter().map(|&x| (x, x.cos())).collect(),
                    style: Style::Dashed,
                    markers: true,
                    ..Series::default()
                },
                Series {
                    label: "dotted".into(),
                    points: vec![(0.0, 0.5), (f64::NAN, 1.0), (5.0, -0.5), (10.0, 0.25)],
                    style: Style::Dotted,
                    color: Some("black".into()),
                    width: 2.0,
                    markers: false,
                },
            ],
            legend: Legend::BottomLeft,
            annotations: vec![Annotation { x: 5.0, y: 0.0, text: "mid <leg>".into() }],
            y_log: false,
        }
    }

    fn sample_parallel(lines: usize) -> ParallelCoordinates {
        let mut state = 12345u64;
        let mut rnd = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let axes = (0..5i32)
            .map(|j| Axis {
                label: format!("column {j} & more"),
                values: (0..lines).map(|_| if j == 3 { 7.0 } else { rnd() * 10f64.powi(j - 2) }).collect(),
                scale: Scale::Auto,
                levels: Vec::new(),
            })
            .collect();
        ParallelCoordinates {
            title: "Designs".into(),
            axes,
            lines,
            highlight: (0..lines).step_by(10).collect(),
            highlight_label: "best".into(),
            base_label: format!("all {lines} designs"),
            ..ParallelCoordinates::default()
        }
    }

    #[test]
    fn line_chart_svg_parses_and_escapes() {
        let svg = line_chart_svg(&sample_chart(), 640, 400);
        raster::parse(&svg).expect("usvg parses the chart");
        assert!(svg.contains("Sample &lt;chart&gt; &amp; &quot;quotes&quot;"));
        assert!(svg.contains("mid &lt;leg&gt;"));
        assert!(svg.contains("font-family=\"DejaVu Sans\""));
        assert!(svg.contains("stroke-dasharray"));
    }

    #[test]
    fn parallel_svg_parses() {
        let p = sample_parallel(300);
        let svg = parallel_coordinates_svg(&p, 900, 500);
        raster::parse(&svg).expect("usvg parses the plot");
        // The constant column (j = 3) gets no axis: it is listed with its value.
        assert!(svg.contains("constant in every design: column 3 &amp; more = 7"), "constant column listed");
        assert_eq!(svg.matches("column 3 &amp; more").count(), 1, "and not drawn as an axis");
        assert!(svg.contains("column 0 &amp; more"));
        // Coordinates carry at most one decimal.
        let pts = svg.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
        for n in pts.split([' ', ',']) {
            assert!(n.split('.').nth(1).is_none_or(|d| d.len() == 1), "{n}");
        }
    }

    #[test]
    fn parallel_subsamples_large_sets_and_says_so() {
        let mut p = sample_parallel(45_000);
        p.axes.truncate(2);
        p.highlight = vec![1, 5, 7, 7, 999_999]; // duplicates and out-of-range are ignored
        let svg = parallel_coordinates_svg(&p, 600, 400);
        assert!(svg.contains("(every 3rd of 45,000 shown)"), "legend notes the subsample");
        let polylines = svg.matches("<polyline").count();
        assert_eq!(polylines, 15_000 + 3);
    }

    #[test]
    fn ticks_are_nice() {
        for (lo, hi) in [(0.0, 1.0), (300.0, 450.0), (0.0, 0.01), (-3.7, 12.2), (1e-5, 7.3e-4), (0.0, 1.4e6), (99.0, 101.0)] {
            let (step, ticks) = nice_ticks(lo, hi, 6);
            let mantissa = step / 10f64.powf(step.log10().floor());
            assert!([1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9), "step {step} for {lo}..{hi}");
            assert!(ticks.len() >= 2 && ticks.len() <= 13, "{lo}..{hi}: {ticks:?}");
            assert!(ticks.iter().all(|&t| t >= lo - step * 1e-6 && t <= hi + step * 1e-6));
            for t in &ticks {
                let k = t / step;
                assert!((k - k.round()).abs() < 1e-6, "tick {t} not a multiple of {step}");
            }
        }
        let (step, ticks) = nice_ticks(300.0, 450.0, 6);
        assert_eq!(step, 50.0);
        assert_eq!(ticks, vec![300.0, 350.0, 400.0, 450.0]);
        let (step, ticks) = nice_ticks(0.0, 100.0, 5);
        assert_eq!(tick_labels(&ticks, step), ["0", "20", "40", "60", "80", "100"]);
        let (step, ticks) = nice_ticks(0.0, 0.01, 5);
        assert_eq!(tick_labels(&ticks, step), ["0", "0.002", "0.004", "0.006", "0.008", "0.01"]);
        let (step, ticks) = nice_ticks(0.0, 0.0012, 6);
        assert_eq!(step, 2e-4);
        assert_eq!(tick_labels(&ticks, step), ["0", "2e-4", "4e-4", "6e-4", "8e-4", "1e-3", "1.2e-3"]);
        let (step, ticks) = nice_ticks(-1.0, 1.0, 4);
        assert_eq!(tick_labels(&ticks, step), ["-1", "-0.5", "0", "0.5", "1"]);
        assert_eq!(tick_labels(&[0.0, 1e6, 2e6], 1e6), ["0", "1e6", "2e6"]);
        assert_eq!(tick_labels(&[1.5e6], 5e5), ["1.5e6"]);
        assert_eq!(ticks::compact(0.000512), "5.12e-4");
        assert_eq!(ticks::compact(15500.4), "15500");
        assert_eq!(ticks::compact(-2.0), "-2");
        assert_eq!(ticks::compact(0.12345), "0.1235");
        assert_eq!(ticks::compact(1.4e6), "1.4e6");
        assert_eq!(ticks::group_thousands(1_400_000), "1,400,000");
        assert_eq!(ticks::group_thousands(999), "999");
        assert_eq!(ticks::ordinal(10), "10th");
        assert_eq!(ticks::ordinal(21), "21st");
        assert_eq!(ticks::ordinal(12), "12th");
    }

    #[test]
    fn log_ticks_are_decades_or_mantissas() {
        let t = log_ticks(-2.0, 4.0, 8);
        let labels: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(labels, ["0.01", "0.1", "1", "10", "100", "1000", "10000"]);
        assert!(t.iter().all(|(p, l)| (10f64.powf(*p) - l.parse::<f64>().unwrap()).abs() < 1e-9 * 10f64.powf(*p)));
        // Ten decades, at most about `target` ticks.
        assert!(log_ticks(-2.0, 8.0, 5).len() <= 6);
        // Under two decades: the 2s and 5s too; under a factor of two: plain nice ticks.
        assert_eq!(log_ticks(0.0, 1.0, 6).iter().map(|x| x.1.as_str()).collect::<Vec<_>>(), ["1", "2", "5", "10"]);
        for (lo, hi) in [(0.65, 0.8), (0.0, 0.2), (-3.1, -2.9)] {
            let t = log_ticks(lo, hi, 5);
            assert!(t.len() >= 2, "{lo}..{hi}: {t:?}");
            assert!(t.windows(2).all(|w| w[0].0 < w[1].0) && t.iter().all(|x| x.0 >= lo - 1e-9 && x.0 <= hi + 1e-9), "{t:?}");
        }
    }

    #[test]
    fn a_log_axis_keeps_every_positive_point_inside() {
        let pts: Vec<(f64, f64)> = (0..14).map(|i| (i as f64, 10f64.powf(i as f64 * 4.0 / 13.0))).collect();
        let chart =
            LineChart { y_log: true, series: vec![Series { style: Style::Points, ..Series::new("c", pts) }], ..LineChart::default() };
        let svg = line_chart_svg(&chart, 500, 400);
        raster::parse(&svg).unwrap();
        assert_eq!(svg.matches("<circle").count(), 14 + 1, "14 dots and the legend's");
        assert!(svg.contains(">10000</text>") && svg.contains(">1</text>"), "decade labels");
    }

    #[test]
    fn nan_and_inf_are_skipped() {
        let chart = LineChart {
            series: vec![Series::new("gappy", vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 4.0), (f64::INFINITY, 5.0), (5.0, 6.0)])],
            ..LineChart::default()
        };
        let svg = line_chart_svg(&chart, 400, 300);
        raster::parse(&svg).unwrap();
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        // Only the (2,3)-(3,4) pair forms a line; the range comes from the finite points only.
        assert_eq!(svg.matches("<polyline").count(), 1);
        // Nothing but NaN: a valid, empty chart.
        let empty = LineChart { series: vec![Series::new("nan", vec![(f64::NAN, f64::NAN)])], ..LineChart::default() };
        raster::parse(&line_chart_svg(&empty, 400, 300)).unwrap();
        // A non-finite explicit range falls back to the data.
        let bad = LineChart { x_range: Some((f64::NAN, 1.0)), ..chart };
        raster::parse(&line_chart_svg(&bad, 400, 300)).unwrap();
    }

    #[test]
    fn explicit_range_clips_lines() {
        let chart = LineChart {
            x_range: Some((0.0, 10.0)),
            y_range: Some((0.0, 10.0)),
            series: vec![Series::new("steep", (0..=20).map(|i| (i as f64, (i * i) as f64)).collect())],
            ..LineChart::default()
        };
        let svg = line_chart_svg(&chart, 400, 300);
        // Every polyline vertex is inside the plot frame.
        let frame = svg.split("<rect x=\"").nth(1).unwrap();
        let nums: Vec<f64> = frame.split('"').filter_map(|s| s.parse::<f64>().ok()).take(4).collect::<Vec<_>>();
        let (fx, fy, fw, fh) = (nums[0], nums[1], nums[2], nums[3]);
        let pts = svg.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
        for pair in pts.split(' ') {
            let (x, y) = pair.split_once(',').unwrap();
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(x >= fx - 0.05 && x <= fx + fw + 0.05 && y >= fy - 0.05 && y <= fy + fh + 0.05, "{pair}");
        }
    }

    #[test]
    fn png_has_expected_size() {
        let svg = line_chart_svg(&sample_chart(), 640, 400);
        let png = svg_to_png(&svg, 1.0).unwrap();
        assert_eq!(png_size(&png), (640, 400));
        let png = svg_to_png(&svg, 1.5).unwrap();
        assert_eq!(png_size(&png), (960, 600));
        let svg = parallel_coordinates_svg(&sample_parallel(50), 301, 203);
        assert_eq!(png_size(&svg_to_png(&svg, 2.0).unwrap()), (602, 406));
        assert!(svg_to_png(&svg, 0.0).is_err());
        assert!(svg_to_png("<not svg", 1.0).is_err());
    }

    #[test]
    fn text_is_rendered_with_the_bundled_font() {
        // A chart with only a title: if the font were missing the text would be dropped and the
        // image would be blank white.
        let svg = line_chart_svg(&LineChart { title: "Title".into(), ..LineChart::default() }, 200, 120);
        let tree = raster::parse(&svg).unwrap();
        let mut texts = 0;
        fn count(g: &resvg::usvg::Group, texts: &mut usize) {
            for n in g.children() {
                match n {
                    resvg::usvg::Node::Text(t) => {
                        assert!(!t.flattened().children().is_empty(), "text was shaped into glyph paths");
                        *texts += 1;
                    }
                    resvg::usvg::Node::Group(g) => count(g, texts),
                    _ => {}
                }
            }
        }
        count(tree.root(), &mut texts);
        assert!(texts > 0);
    }

    #[test]
    fn rendering_is_deterministic() {
        let c = sample_chart();
        let a = line_chart_svg(&c, 500, 350);
        let b = line_chart_svg(&c, 500, 350);
        assert_eq!(a, b);
        assert_eq!(svg_to_png(&a, 1.0).unwrap(), svg_to_png(&b, 1.0).unwrap());
        let p = sample_parallel(500);
        let a = parallel_coordinates_svg(&p, 700, 400);
        assert_eq!(a, parallel_coordinates_svg(&p, 700, 400));
        assert_eq!(svg_to_png(&a, 1.0).unwrap(), svg_to_png(&a, 1.0).unwrap());
    }

    #[test]
    fn banded_rendering_matches_a_single_render() {
        for svg in [line_chart_svg(&sample_chart(), 500, 300), parallel_coordinates_svg(&sample_parallel(400), 500, 300)] {
            let tree = raster::parse(&svg).unwrap();
            let (w, h) = (750u32, 450u32);
            let render = |bands: u32| {
                let mut pm = resvg::tiny_skia::Pixmap::new(w, h).unwrap();
                raster::render_bands(&tree, 1.5, w, h, bands, pm.data_mut()).unwrap();
                pm.take()
            };
            let one = render(1);
            for bands in [2, 3, 7] {
                let many = render(bands);
                // tiny-skia clips edges at the band's top and bottom, which can move a pixel's
                // anti-aliasing coverage by a sixteenth or two: invisible, and still the same
                // bytes every time for a given image size.
                let diffs: Vec<u8> = one
                    .chunks(4)
                    .zip(many.chunks(4))
                    .filter(|(a, b)| a != b)
                    .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap())
                    .collect();
                let max = diffs.iter().copied().max().unwrap_or(0);
                eprintln!("{bands} bands: {} pixels differ, by at most {max}", diffs.len());
                assert!(diffs.len() * 50 < (w * h) as usize, "{bands} bands: {} pixels differ", diffs.len());
                assert!(max <= 64, "{bands} bands: a pixel differs by {max}");
                assert_eq!(render(bands), many, "the same bands give the same bytes");
            }
        }
    }

    #[test]
    fn numbers_are_rounded_to_one_decimal() {
        assert_eq!(svg::num(1.25), "1.3");
        assert_eq!(svg::num(-0.04), "0");
        assert_eq!(svg::num(3.0), "3");
        assert_eq!(svg::num(-12.36), "-12.4");
        assert_eq!(svg::num(f64::NAN), "0");
    }
}

/// Writes example figures to /tmp/rdaa-plots/ for looking at:
/// `cargo test --lib plot::examples -- --ignored`.
#[cfg(test)]
mod examples {
    use super::*;
    use std::f64::consts::PI;

    fn write(name: &str, svg: &str) {
        let dir = std::path::Path::new("/tmp/rdaa-plots");
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(dir.join(format!("{name}.svg")), svg).unwrap();
        let t = std::time::Instant::now();
        let png = svg_to_png(svg, 2.0).unwrap();
        eprintln!("{name}: SVG {} bytes, PNG {} bytes in {:.2?}", svg.len(), png.len(), t.elapsed());
        std::fs::write(dir.join(format!("{name}.png")), png).unwrap();
    }

    #[test]
    #[ignore]
    fn write_example_figures() {
        // (1) Power loading vs effective disk loading, ideal hover (momentum theory).
        let (r, rho) = (0.3, 1.2163894);
        let a = PI * r * r;
        let pts: Vec<(f64, f64)> = (0..=800)
            .map(|i| {
                let vi = i as f64 * 0.0625;
                let t = 2.0 * rho * a * vi * vi;
                let p = t * vi;
                (t / a, t / (p / 1000.0))
            })
            .collect();
        let c1 = LineChart {
            title: "Power Loading vs Effective Disk Loading".into(),
            x_label: "Effective Disk Loading (N/m^2)".into(),
            y_label: "Power Loading (N/kW)".into(),
            x_range: Some((300.0, 450.0)),
            y_range: Some((0.0, 100.0)),
            series: vec![Series { label: "ideal rotor, R = 0.3 m".into(), points: pts, width: 2.0, ..Series::default() }],
            legend: Legend::TopRight,
            annotations: vec![],
            y_log: false,
        };
        write("1_power_loading", &line_chart_svg(&c1, 800, 500));

        // (2) C_P vs C_T for three models.
        let ct: Vec<f64> = (0..=50).map(|i| i as f64 * 0.0002).collect();
        let ideal: Vec<(f64, f64)> = ct.iter().map(|&c| (c, c.powf(1.5) / 2f64.sqrt())).collect();
        let with_k: Vec<(f64, f64)> = ct.iter().map(|&c| (c, 1.15 * c.powf(1.5) / 2f64.sqrt())).collect();
        let full: Vec<(f64, f64)> = ct.iter().map(|&c| (c, 1.15 * c.powf(1.5) / 2f64.sqrt() + 0.1 * 0.01 / 8.0)).collect();
        let c2 = LineChart {
            title: "Power Coefficient (C_P) vs Thrust Coefficient (C_T)".into(),
            x_label: "Thrust Coefficient, C_T".into(),
            y_label: "Power Coefficient, C_P".into(),
            x_range: Some((0.0, 0.01)),
            y_range: None,
            series: vec![
                Series { label: "Ideal (momentum theory)".into(), points: ideal, style: Style::Dashed, width: 1.8, ..Series::default() },
                Series {
                    label: "Induced power factor k = 1.15".into(),
                    points: with_k,
                    style: Style::Dotted,
                    width: 2.2,
                    ..Series::default()
                },
                Series { label: "k = 1.15 + profile (σ = 0.1, C_d0 = 0.01)".into(), points: full, width: 1.8, ..Series::default() },
            ],
            legend: Legend::TopLeft,
            annotations: vec![],
            y_log: false,
        };
        write("2_cp_vs_ct", &line_chart_svg(&c2, 800, 500));

        // (3) Mission profile.
        type Leg = (&'static str, (f64, f64), (f64, f64));
        let legs: [Leg; 8] = [
            ("Take-off", (0.0, 0.0), (0.0, 30.0)),
            ("Climb", (0.0, 30.0), (1500.0, 120.0)),
            ("Cruise out", (1500.0, 120.0), (9000.0, 120.0)),
            ("Loiter", (9000.0, 120.0), (9000.0, 120.0)),
            ("Descend", (9000.0, 120.0), (10500.0, 40.0)),
            ("Survey", (10500.0, 40.0), (13000.0, 40.0)),
            ("Cruise back", (13000.0, 40.0), (22000.0, 100.0)),
            ("Land", (22000.0, 100.0), (23500.0, 0.0)),
        ];
        let mut path = vec![(0.0, 0.0)];
        for (_, _, b) in legs.iter() {
            if path.last() != Some(b) {
                path.push(*b);
            }
        }
        let annotations = legs
            .iter()
            .filter(|(n, _, _)| *n != "Take-off")
            .map(|(n, a, b)| Annotation { x: (a.0 + b.0) / 2.0, y: a.1.max(b.1), text: n.to_string() })
            .collect();
        let c3 = LineChart {
            title: "Mission Profile".into(),
            x_label: "Distance (m)".into(),
            y_label: "Altitude AGL (m)".into(),
            x_range: None,
            y_range: Some((0.0, 150.0)),
            series: vec![Series { label: "flight path".into(), points: path, width: 2.0, markers: true, ..Series::default() }],
            legend: Legend::None,
            annotations,
            y_log: false,
        };
        write("3_mission_profile", &line_chart_svg(&c3, 900, 420));

        // (4) Parallel coordinates: 16 axes, 20,000 records, 200 highlighted.
        let n = 20_000;
        let mut state = 0x2545F4914F6CDD1Du64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let names = [
            "Rotor radius (m)",
            "Blade chord (m)",
            "Number of blades",
            "Tip speed (m/s)",
            "Solidity",
            "Disk loading (N/m^2)",
            "Battery mass (kg)",
            "Motor Kv (rpm/V)",
            "Gross mass (kg)",
            "Hover power (W)",
            "Cruise speed (m/s)",
            "Figure of merit",
            "Endurance (min)",
            "Range (km)",
            "Full-Sim fuel (kg)",
            "Cost index",
        ];
        let mut cols: Vec<Vec<f64>> = (0..16).map(|_| Vec::with_capacity(n)).collect();
        for _ in 0..n {
            let r = 0.2 + 0.3 * rnd();
            let c = 0.02 + 0.05 * rnd();
            let b = (2 + (rnd() * 4.0) as i32) as f64;
            let tip = 120.0 + 100.0 * rnd();
            let sigma = b * c / (PI * r);
            let batt = 0.5 + 4.0 * rnd();
            let kv = 300.0 + 900.0 * rnd();
            let mass = 2.0 + batt + 3.0 * rnd();
            let dl = mass * 9.81 / (PI * r * r * 4.0);
            let p = mass * 9.81 * (dl / (2.0 * 1.225)).sqrt() / 0.7;
            let v = 10.0 + 15.0 * rnd();
            let fm = 0.55 + 0.2 * rnd();
            let endurance = batt * 180.0 * 3600.0 / p / 60.0 * fm;
            let range = endurance * 60.0 * v / 1000.0 * 0.6;
            let fuel = p / 1000.0 * (1.0 + 0.3 * rnd()) * 0.08 + 0.002 * (mass - 4.0).powi(2);
            let cost = mass * 150.0 + b * 80.0 + batt * 200.0 * (0.8 + 0.4 * rnd());
            for (j, val) in [r, c, b, tip, sigma, dl, batt, kv, mass, p, v, fm, endurance, range, fuel, cost].into_iter().enumerate() {
                cols[j].push(val);
            }
        }
        let fuel = &cols[14];
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| fuel[a].total_cmp(&fuel[b]).then(a.cmp(&b)));
        let highlight: Vec<usize> = order[..200].to_vec();
        let pc = ParallelCoordinates {
            title: "Design Space: 16 Parameters and Metrics".into(),
            axes: names
                .iter()
                .zip(cols)
                .map(|(l, v)| Axis { label: l.to_string(), values: v, scale: Scale::Auto, levels: Vec::new() })
                .collect(),
            lines: n,
            highlight,
            highlight_label: "200 lowest Full-Sim fuel".into(),
            base_label: "all 20,000 designs".into(),
            ..ParallelCoordinates::default()
        };
        let t = std::time::Instant::now();
        let svg = parallel_coordinates_svg(&pc, 1400, 700);
        eprintln!("parallel SVG written in {:.2?}", t.elapsed());
        write("4_parallel", &svg);

        // (5) Subsampled: 1,400,000 records (only 2 columns' worth of variety, cheap to make).
        let n = 1_400_000;
        let axes: Vec<Axis> = (0..6)
            .map(|j| Axis {
                label: format!("Parameter {}", j + 1),
                values: (0..n).map(|i| ((i * (j + 3) * 7919) % 10007) as f64 / 10007.0 * (j + 1) as f64).collect(),
                scale: Scale::Auto,
                levels: Vec::new(),
            })
            .collect();
        let pc = ParallelCoordinates {
            title: "Subsampled".into(),
            axes,
            lines: n,
            highlight: (0..200).map(|i| i * 5003).collect(),
            highlight_label: "200 picked".into(),
            base_label: "designs".into(),
            ..ParallelCoordinates::default()
        };
        write("5_parallel_subsampled", &parallel_coordinates_svg(&pc, 900, 450));
    }
}
