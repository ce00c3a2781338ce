//! SVG line charts (plotters' SVG backend; text as SVG `<text>`, so no system fonts are needed).

use crate::error::{Error, Result};
use plotters::prelude::*;

/// One named curve of (x, y) points.
pub struct Series<'a> {
    pub name: &'a str,
    pub points: &'a [(f64, f64)],
}

/// Colours of successive series (the colour-blind-safe Okabe–Ito set, then four more).
const PALETTE: [RGBColor; 11] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(180, 160, 20),
    RGBColor(120, 94, 240),
    RGBColor(160, 82, 45),
    RGBColor(100, 100, 100),
];

/// (x min, x max, y min, y max) of the finite points; infinities when there are none.
fn bounds<'a>(points: impl Iterator<Item = &'a (f64, f64)>) -> (f64, f64, f64, f64) {
    points.filter(|(x, y)| x.is_finite() && y.is_finite()).fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(x0, x1, y0, y1), &(x, y)| (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
    )
}

/// `lo..hi` widened by `pad` of its span on each side; a single value gets a unit-wide range
/// around it, no value at all 0..1.
fn axis_range(lo: f64, hi: f64, pad: f64) -> std::ops::Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    if hi <= lo {
        let half = 0.5 * lo.abs().max(1.0);
        return (lo - half)..(hi + half);
    }
    let p = pad * (hi - lo);
    (lo - p)..(hi + p)
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// The layout of one chart: an optional caption, the margin and the label areas' sizes.
struct Frame<'t> {
    caption: Option<&'t str>,
    margin: u32,
    x_label_area: u32,
    y_label_area: u32,
}

/// A cartesian chart on `area` over `x` × `y`, laid out by `frame`.
fn chart_on<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    frame: &Frame,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> std::result::Result<Chart<'a, 'b>, String> {
    let mut builder = ChartBuilder::on(area);
    if let Some(caption) = frame.caption {
        builder.caption(caption, ("sans-serif", 22));
    }
    builder
        .margin(frame.margin)
        .x_label_area_size(frame.x_label_area)
        .y_label_area_size(frame.y_label_area)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())
}

/// The grid and the axis labels (linear or logarithmic axes).
fn draw_mesh<X, Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, plotters::coord::cartesian::Cartesian2d<X, Y>>,
    x_label: &str,
    y_label: &str,
) -> std::result::Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged + plotters::coord::ranged1d::ValueFormatter<X::ValueType>,
    Y: plotters::coord::ranged1d::Ranged + plotters::coord::ranged1d::ValueFormatter<Y::ValueType>,
{
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())
}

/// Each series as a line in the next palette colour, with its legend entry.
fn draw_lines(chart: &mut Chart, series: &[Series], width: u32) -> std::result::Result<(), String> {
    for (i, s) in series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                colour.stroke_width(width),
            ))
            .map_err(|e| e.to_string())?
            .label(s.name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    Ok(())
}

/// The legend box.
fn draw_legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> std::result::Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// Writes SVG text to its target, whole or not at all.
pub fn write_svg(target: &crate::output::target::Target, svg: &str) -> Result<()> {
    crate::output::target::write_atomic(target, svg.as_bytes(), "the plot")
}

/// A chart of `series` as lines, with a title, axis labels (give the units) and a legend: SVG.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<String> {
    let mut svg = String::new();
    draw_line_chart(&mut svg, title, x_label, y_label, series)?;
    Ok(svg)
}

fn draw_line_chart(
    svg: &mut String,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let fail = |e: String| Error::Run(format!("drawing the plot `{title}`: {e}"));
    let (x0, x1, y0, y1) = bounds(series.iter().flat_map(|s| s.points.iter()));
    let root = SVGBackend::with_string(svg, (960, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let frame = Frame {
        caption: Some(title),
        margin: 12,
        x_label_area: 48,
        y_label_area: 72,
    };
    let mut chart = chart_on(
        &root,
        &frame,
        axis_range(x0, x1, 0.0),
        axis_range(y0, y1, 0.05),
    )
    .map_err(fail)?;
    draw_mesh(&mut chart, x_label, y_label).map_err(fail)?;
    draw_lines(&mut chart, series, 2).map_err(fail)?;
    if series.len() > 1 {
        draw_legend(&mut chart).map_err(fail)?;
    }
    root.present().map_err(|e| fail(e.to_string()))
}

/// One group's first front (sorted along x) and its knee.
pub struct FrontGroup {
    pub label: String,
    pub front: Vec<(f64, f64)>,
    pub knee: Option<(f64, f64)>,
}

/// A Pareto chart: `cloud` (every run) as faint dots, each group's front as a line with
/// markers and its knee circled and labelled, `baseline` (the passive unit) as black crosses.
pub fn front_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    cloud: &[(f64, f64)],
    groups: &[FrontGroup],
    baseline: &[(f64, f64)],
) -> Result<String> {
    let mut svg = String::new();
    draw_front_chart(&mut svg, title, x_label, y_label, cloud, groups, baseline)?;
    Ok(svg)
}

fn draw_front_chart(
    svg: &mut String,
    title: &str,
    x_label: &str,
    y_label: &str,
    cloud: &[(f64, f64)],
    groups: &[FrontGroup],
    baseline: &[(f64, f64)],
) -> Result<()> {
    let fail = |e: String| Error::Run(format!("drawing the plot `{title}`: {e}"));
    let all = cloud
        .iter()
        .chain(groups.iter().flat_map(|g| g.front.iter()))
        .chain(baseline);
    let (x0, x1, y0, y1) = bounds(all);
    let root = SVGBackend::with_string(svg, (960, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let frame = Frame {
        caption: Some(title),
        margin: 12,
        x_label_area: 48,
        y_label_area: 80,
    };
    let mut chart = chart_on(
        &root,
        &frame,
        axis_range(x0, x1, 0.05),
        axis_range(y0, y1, 0.05),
    )
    .map_err(fail)?;
    draw_mesh(&mut chart, x_label, y_label).map_err(fail)?;
    let faint = RGBColor(170, 170, 170);
    chart
        .draw_series(cloud.iter().map(|&p| Circle::new(p, 2, faint.filled())))
        .map_err(|e| fail(e.to_string()))?
        .label("runs")
        .legend(move |(x, y)| Circle::new((x + 10, y), 3, faint.filled()));
    for (i, g) in groups.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(
                g.front.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(|e| fail(e.to_string()))?
            .label(g.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(g.front.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(|e| fail(e.to_string()))?;
        if let Some(k) = g.knee {
            chart
                .draw_series([EmptyElement::at(k)
                    + Circle::new((0, 0), 9, BLACK.stroke_width(2))
                    + Text::new("knee", (12, -14), ("sans-serif", 15))])
                .map_err(|e| fail(e.to_string()))?;
        }
    }
    if !baseline.is_empty() {
        chart
            .draw_series(
                baseline
                    .iter()
                    .map(|&p| Cross::new(p, 6, BLACK.stroke_width(2))),
            )
            .map_err(|e| fail(e.to_string()))?
            .label("passive")
            .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
    }
    draw_legend(&mut chart).map_err(fail)?;
    root.present().map_err(|e| fail(e.to_string()))
}

/// One panel of a stacked chart: its axis labels and curves.
pub struct Panel<'a> {
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
}

/// Panels stacked one above the other (time histories, unit curves), one SVG.
pub fn stacked_chart(title: &str, panels: &[Panel]) -> Result<String> {
    let mut svg = String::new();
    draw_stacked_chart(&mut svg, title, panels)?;
    Ok(svg)
}

/// Each panel of a stacked chart (the title is the whole chart's).
const PANEL: Frame<'static> = Frame {
    caption: None,
    margin: 8,
    x_label_area: 36,
    y_label_area: 80,
};

fn draw_stacked_chart(svg: &mut String, title: &str, panels: &[Panel]) -> Result<()> {
    let fail = |e: String| Error::Run(format!("drawing the plot `{title}`: {e}"));
    let height = 40 + 220 * panels.len() as u32;
    let root = SVGBackend::with_string(svg, (960, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| fail(e.to_string()))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(&areas) {
        let (x0, x1, y0, y1) = bounds(panel.series.iter().flat_map(|s| s.points.iter()));
        let mut chart = chart_on(
            area,
            &PANEL,
            axis_range(x0, x1, 0.0),
            axis_range(y0, y1, 0.05),
        )
        .map_err(fail)?;
        draw_mesh(&mut chart, panel.x_label, panel.y_label).map_err(fail)?;
        draw_lines(&mut chart, &panel.series, 1).map_err(fail)?;
        if panel.series.len() > 1 {
            draw_legend(&mut chart).map_err(fail)?;
        }
    }
    root.present().map_err(|e| fail(e.to_string()))
}

/// A log-log chart of 1/3-octave spectra (`runs`, solid, one colour each) over exposure
/// boundaries (`boundaries`, dashed grey, each labelled with its time at its right end): the
/// paper's Fig. 10 view. Non-positive values are left out (a log axis cannot show them).
pub fn spectrum_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    runs: &[Series],
    boundaries: &[Series],
) -> Result<String> {
    use plotters::coord::combinators::IntoLogRange;
    let fail = |e: String| Error::Run(format!("drawing the plot `{title}`: {e}"));
    let positive = |s: &Series| -> Vec<(f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|&(x, y)| x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite())
            .collect()
    };
    let run_points: Vec<Vec<(f64, f64)>> = runs.iter().map(positive).collect();
    let boundary_points: Vec<Vec<(f64, f64)>> = boundaries.iter().map(positive).collect();
    let (x0, x1, y0, y1) = bounds(run_points.iter().chain(&boundary_points).flatten());
    let (x0, x1) = if x0.is_finite() {
        (x0, x1)
    } else {
        (1.0, 80.0)
    };
    let (y0, y1) = if y0.is_finite() {
        (y0, y1)
    } else {
        (0.01, 10.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(
                (x0 / 1.1..x1 * 1.1).log_scale(),
                (y0 / 1.5..y1 * 1.5).log_scale(),
            )
            .map_err(|e| fail(e.to_string()))?;
        draw_mesh(&mut chart, x_label, y_label).map_err(fail)?;
        let grey = RGBColor(120, 120, 120);
        for (s, points) in boundaries.iter().zip(&boundary_points) {
            chart
                .draw_series(DashedLineSeries::new(
                    points.iter().copied(),
                    6,
                    4,
                    grey.stroke_width(1),
                ))
                .map_err(|e| fail(e.to_string()))?;
            if let Some(&end) = points.last() {
                chart
                    .draw_series([Text::new(
                        s.name.to_string(),
                        end,
                        ("sans-serif", 13).into_font().color(&grey),
                    )])
                    .map_err(|e| fail(e.to_string()))?;
            }
        }
        for (i, (s, points)) in runs.iter().zip(&run_points).enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    colour.stroke_width(2),
                ))
                .map_err(|e| fail(e.to_string()))?
                .label(s.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| fail(e.to_string()))?;
        }
        if !runs.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| fail(e.to_string()))?;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    Ok(svg)
}

/// One bar of a bar chart: its value and its interval (NaN ends: none drawn).
#[derive(Clone, Copy, Debug)]
pub struct Bar {
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

/// One panel of a horizontal bar chart: a row per label (top first), and in each row one bar
/// per series (S1 and ST of a factor), each with its interval as a whisker.
pub struct BarPanel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub labels: &'a [String],
    /// Each series' name and its bar in every row.
    pub series: &'a [(&'a str, Vec<Bar>)],
}

/// Horizontal bar charts with interval whiskers, one panel per entry stacked: SVG.
pub fn bar_chart(title: &str, panels: &[BarPanel]) -> Result<String> {
    let mut svg = String::new();
    let fail = |e: String| Error::Run(format!("drawing the plot `{title}`: {e}"));
    let rows: usize = panels.iter().map(|p| p.labels.len().max(1)).sum();
    let height = 40 + panels.len() as u32 * 90 + rows as u32 * 44;
    {
        let root = SVGBackend::with_string(&mut svg, (960, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let titled = root
            .titled(title, ("sans-serif", 22))
            .map_err(|e| fail(e.to_string()))?;
        let sizes: Vec<u32> = panels
            .iter()
            .map(|p| 90 + p.labels.len().max(1) as u32 * 44)
            .collect();
        let mut rest = titled;
        for (panel, &size) in panels.iter().zip(&sizes) {
            let (area, below) = rest.split_vertically(size);
            draw_bar_panel(&root, &area, panel).map_err(fail)?;
            rest = below;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    Ok(svg)
}

/// One panel: bars from 0 along x, rows along y (the first label on top), labels drawn left of
/// the rows on `root` at the rows' pixel positions.
fn draw_bar_panel(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &BarPanel,
) -> std::result::Result<(), String> {
    let n = panel.labels.len();
    let ends = panel.series.iter().flat_map(|(_, bars)| {
        bars.iter()
            .flat_map(|b| [b.value, b.low, b.high])
            .filter(|v| v.is_finite())
    });
    let (lo, hi) = ends.fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let x = axis_range(lo, hi.max(lo + 1e-12), 0.05);
    let frame = Frame {
        caption: Some(panel.title),
        margin: 10,
        x_label_area: 40,
        y_label_area: 260,
    };
    let mut chart = chart_on(area, &frame, x, -0.5..n.max(1) as f64 - 0.5)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label)
        .y_labels(0)
        .disable_y_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    let m = panel.series.len().max(1) as f64;
    let height = 0.8 / m;
    // Row r's centre: the first label on top.
    let row_y = |r: usize| (n - 1 - r) as f64;
    for (s, (name, bars)) in panel.series.iter().enumerate() {
        let colour = PALETTE[s % PALETTE.len()];
        let top = |r: usize| row_y(r) + 0.4 - s as f64 * height;
        chart
            .draw_series(
                bars.iter()
                    .enumerate()
                    .filter(|(_, b)| b.value.is_finite())
                    .map(|(r, b)| {
                        Rectangle::new(
                            [(0.0, top(r)), (b.value, top(r) - height)],
                            colour.mix(0.8).filled(),
                        )
                    }),
            )
            .map_err(|e| e.to_string())?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], colour.filled()));
        let whiskers = bars
            .iter()
            .enumerate()
            .filter(|(_, b)| b.low.is_finite() && b.high.is_finite());
        for (r, b) in whiskers {
            let y = top(r) - height / 2.0;
            let cap = height / 4.0;
            let lines = [
                vec![(b.low, y), (b.high, y)],
                vec![(b.low, y - cap), (b.low, y + cap)],
                vec![(b.high, y - cap), (b.high, y + cap)],
            ];
            chart
                .draw_series(
                    lines
                        .into_iter()
                        .map(|l| PathElement::new(l, BLACK.stroke_width(1))),
                )
                .map_err(|e| e.to_string())?;
        }
    }
    let x_left = chart.x_range().start;
    let style =
        ("sans-serif", 14)
            .into_font()
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Right,
                plotters::style::text_anchor::VPos::Center,
            ));
    for (r, label) in panel.labels.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(x_left, row_y(r)));
        root.draw(&Text::new(label.clone(), (px - 8, py), style.clone()))
            .map_err(|e| e.to_string())?;
    }
    if panel.series.len() > 1 {
        draw_legend(&mut chart)?;
    }
    Ok(())
}
