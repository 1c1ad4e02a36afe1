//! `--plot`: frames per second against photon-map size, one line per gather
//! and depth, both axes logarithmic.

use super::{CellStatus, Report};
use crate::error::{Error, Result};
use crate::render::ModeName;
use crate::render::{Emission, GatherMode, SortMode};
use plotters::prelude::*;

/// The plots' one font, embedded (src/bench/fonts/LICENSE).
const FONT: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// Makes the embedded font plotters' "sans-serif", once.
fn register_font() -> std::result::Result<(), Box<dyn std::error::Error>> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded font does not load".into())
    }
}

/// Draws the sweep into an 8-bit RGB image (width × height × 3 bytes).
pub fn write_plot(report: &Report, width: u32, height: u32) -> Result<Vec<u8>> {
    rendered(width, height, |pixels| draw(report, pixels, width, height))
}

type Drawn = std::result::Result<(), Box<dyn std::error::Error>>;
type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// An 8-bit RGB image (width × height × 3 bytes) that `draw` paints.
fn rendered(width: u32, height: u32, draw: impl FnOnce(&mut [u8]) -> Drawn) -> Result<Vec<u8>> {
    let mut pixels = vec![255u8; width as usize * height as usize * 3];
    draw(&mut pixels).map_err(|e| Error::InvalidSettings(format!("cannot draw the plot: {e}")))?;
    Ok(pixels)
}

/// A white canvas over `pixels` with a title and a grey subtitle; returns
/// the canvas (to present) and the area below the titles.
fn titled<'a>(
    pixels: &'a mut [u8],
    (width, height): (u32, u32),
    title: String,
    subtitle: String,
) -> std::result::Result<(Area<'a>, Area<'a>), Box<dyn std::error::Error>> {
    register_font()?;
    let root = BitMapBackend::with_buffer(pixels, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (header, body) = root.split_vertically(52);
    header.draw(&Text::new(title, (16, 10), ("sans-serif", 18).into_font()))?;
    header.draw(&Text::new(
        subtitle,
        (16, 32),
        ("sans-serif", 12).into_font().color(&BLACK.mix(0.7)),
    ))?;
    Ok((root, body))
}

fn draw(report: &Report, pixels: &mut [u8], width: u32, height: u32) -> Drawn {
    let measured = || {
        report
            .cells
            .iter()
            .filter(|c| c.status != CellStatus::Skipped && c.fps > 0.0)
    };
    // x: log2 of the map side, so every measured size sits on a labelled tick.
    let photons = |size: u32| (size as f64).log2();
    let (x_min, x_max) = measured().fold((f64::MAX, f64::MIN), |(lo, hi), c| {
        (lo.min(photons(c.size)), hi.max(photons(c.size)))
    });
    let (y_min, y_max) = measured().fold((f64::MAX, 0.0f64), |(lo, hi), c| {
        (lo.min(c.fps), hi.max(c.fps))
    });
    if x_max < x_min {
        return Err("no measured cells".into());
    }
    let x_range = (x_min - 0.4)..(x_max + 0.4);
    let y_range = (y_min / 2.0)..(y_max * 2.0);
    let m = &report.machine;
    let title = format!("fps against photon-map size: {}", m.device);
    let subtitle = format!("{}; CPU: {} ({} cores)", m.driver, m.cpu, m.cpu_cores);
    let (root, body) = titled(pixels, (width, height), title, subtitle)?;
    let mut chart = ChartBuilder::on(&body)
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x_range, y_range.log_scale())?;
    chart
        .configure_mesh()
        .x_desc("photon map (N×N photons), log scale")
        .y_desc("frames per second, log scale")
        .x_labels(((x_max - x_min) as usize + 1) * 2 + 1)
        .x_label_formatter(&|x| {
            if (x - x.round()).abs() < 1e-6 {
                let side = 2f64.powf(x.round()) as u32;
                format!("{side}²")
            } else {
                String::new()
            }
        })
        .draw()?;
    let palette = [&BLUE, &RED, &GREEN, &MAGENTA];
    for (gi, &(gather, sort, emit)) in super::variants(&report.config).iter().enumerate() {
        for (di, &depth) in report.config.depths.iter().enumerate() {
            let points: Vec<(f64, f64)> = measured()
                .filter(|c| {
                    c.gather == gather && c.sort == sort && c.emit == emit && c.depth == depth
                })
                .map(|c| (photons(c.size), c.fps))
                .collect();
            if points.is_empty() {
                continue;
            }
            let color = palette[di % palette.len()];
            let style = if gather == GatherMode::Naive {
                color.mix(0.5).stroke_width(1)
            } else {
                color.stroke_width(1 + gi as u32)
            };
            let label = if sort == SortMode::Cpu && emit == Emission::Uniform {
                format!("{} depth {depth}", gather.name())
            } else {
                format!(
                    "{} ({} sort, {}) depth {depth}",
                    gather.name(),
                    sort.name(),
                    emit.name()
                )
            };
            chart
                .draw_series(LineSeries::new(points.clone(), style))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
            let marker = 3 + (gi % 3) as i32;
            chart.draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, marker, color.filled())),
            )?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}

/// `--converge --plot`: relative L1 and RMSE against wall time, both axes
/// logarithmic.
pub fn write_converge_plot(
    report: &super::converge::ConvergeReport,
    width: u32,
    height: u32,
) -> Result<Vec<u8>> {
    rendered(width, height, |pixels| {
        draw_converge(report, pixels, width, height)
    })
}

fn draw_converge(
    report: &super::converge::ConvergeReport,
    pixels: &mut [u8],
    width: u32,
    height: u32,
) -> Drawn {
    let points = &report.points;
    if points.is_empty() {
        return Err("no points".into());
    }
    let (t_min, t_max) = points.iter().fold((f64::MAX, 0.0f64), |(lo, hi), p| {
        (lo.min(p.wall_s), hi.max(p.wall_s))
    });
    let (e_min, e_max) = points.iter().fold((f64::MAX, 0.0f64), |(lo, hi), p| {
        (
            lo.min(p.error.relative_l1),
            hi.max(p.error.relative_rmse.max(p.error.relative_l1)),
        )
    });
    let m = &report.machine;
    let title = format!(
        "error against the exact answer: {} ({}² photons a pass, {} gather)",
        report.scene, report.photon_map_side, report.gather
    );
    let subtitle = format!(
        "{}, {}; CPU: {} ({} cores)",
        m.device, m.driver, m.cpu, m.cpu_cores
    );
    let (root, body) = titled(pixels, (width, height), title, subtitle)?;
    let mut chart = ChartBuilder::on(&body)
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(
            ((t_min / 1.5)..(t_max * 1.5)).log_scale(),
            ((e_min / 1.5)..(e_max * 1.5)).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("wall time, s (log scale)")
        .y_desc("error relative to the mean (log scale)")
        .y_labels(12)
        .y_label_formatter(&|e| format!("{:.1} %", e * 100.0))
        .draw()?;
    type Metric = fn(&super::converge::ImageError) -> f64;
    let series: [(&str, Metric, &RGBColor); 2] = [
        ("relative L1", |e| e.relative_l1, &BLUE),
        ("relative RMSE", |e| e.relative_rmse, &RED),
    ];
    for (label, value, color) in series {
        let line: Vec<(f64, f64)> = points.iter().map(|p| (p.wall_s, value(&p.error))).collect();
        let style = color.stroke_width(2);
        chart
            .draw_series(LineSeries::new(line.clone(), style))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}
